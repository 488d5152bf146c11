use conetrace::reference::cone::{diffuse_directions, trace_cone, ConeKind, ConeSchedule};
use conetrace::reference::traced_grid::TracedGrid;
use conetrace::shared::{builtin_scene, prepare::prepare, Settings};

#[test]
fn probe() {
    let scene = builtin_scene("emissive").unwrap();
    let prep = prepare(&scene, &Settings::default()).unwrap();
    let frame = conetrace::reference::render(&prep);
    let p = &prep.params;
    let traced = TracedGrid::new(&frame.grid);
    let cone = ConeSchedule::new(p, p.diffuse_aperture, &prep.opacity_scale);
    std::fs::write("/tmp/cone_debug", "").unwrap();
    for y in 86..88 {
        let x = 560usize;
        let px = y * 1280 + x;
        let pos = frame.gbuffer.position[px];
        let n = frame.gbuffer.normal[px];
        let origin = [0, 1, 2].map(|c| pos[c] + ((n[c] as i64 * p.cone_start as i64) >> 12) as i32);
        let dirs = diffuse_directions(p, n);
        let r: Vec<String> = dirs
            .iter()
            .map(|&d| {
                eprintln!("--- y{y} dir {:?}", d);
                let s = trace_cone(
                    &traced,
                    p,
                    origin,
                    d,
                    &cone,
                    p.cone_max_distance,
                    ConeKind::Diffuse { n },
                );
                format!("{:4}/{:4}", (s[0] + s[1] + s[2]) / 3, s[3])
            })
            .collect();
        let img = frame.image[px];
        let lum = (img & 255) + ((img >> 8) & 255) + ((img >> 16) & 255);
        println!(
            "y{y} lum {lum:3} pos {:?}: {}",
            pos.map(|c| (c as f64 / 4096.0 * 100.0).round() / 100.0),
            r.join(" ")
        );
    }
}

//! The commands of the ground truth: `truth` and `merge` make it, `compare` and `sweep`
//! measure VCT against it.

use conetrace::{say, tell};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use conetrace::metrics::{check_metric_size, metrics, noise_test};
use conetrace::output::{check_dir, check_file};
use conetrace::reference::truth::{TruthImage, TruthSettings};
use conetrace::report::{escape_html, write_report, Report, BIAS_TOLERANCE};
use conetrace::shared::scene::validate_resolution;
use conetrace::shared::{prepare, Named, Scene, Settings};
use conetrace::sweep::{table_row, targets_section, TABLE_HEADER};
use conetrace::truth_file::{read_truth_with_provenance, scene_hash, write_truth, Provenance};
use conetrace::truth_part::{merge_parts, read_part, write_part, Part};
use conetrace::truth_run::{path_trace, path_trace_sums};

use crate::args::{AgainstTruth, FrameArgs, TruthArgs, TRUTH_BOUNCES};
use crate::commands::print_metrics;

/// Reads a truth EXR for `--truth`, checked against the image size and, where the file says
/// what it renders, against the scene, before any rendering. A file without provenance
/// (another renderer's image of an exported scene) is accepted with a warning.
fn read_truth_for(
    path: &Path,
    scene: &Scene,
    quiet: bool,
) -> Result<(TruthImage, Option<Provenance>)> {
    // The image first: its checks say what is wrong with a file that is not a truth at all.
    let (truth, provenance) = read_truth_with_provenance(path)?;
    if (truth.width, truth.height) != (scene.camera.width, scene.camera.height) {
        bail!(
            "{} is {}x{}, but the VCT image is {}x{}: pass the same --width and --height",
            path.display(),
            truth.width,
            truth.height,
            scene.camera.width,
            scene.camera.height
        );
    }
    let hash = scene_hash(scene);
    match &provenance {
        Some(p) if p.scene != hash => bail!(
            "{} renders another scene (its conetrace.scene is {}, this scene's is {hash}): render the truth of this scene, with the same scene options",
            path.display(),
            p.scene,
        ),
        None if !quiet => tell!(
            "warning: {} carries no conetrace provenance (another renderer's image?): its scene, samples and bounces are unknown",
            path.display()
        ),
        _ => {}
    }
    Ok((truth, provenance))
}

/// The provenance of a truth rendered now.
fn rendered(scene: &Scene, settings: &TruthSettings, spp: u32) -> Provenance {
    Provenance {
        scene: scene_hash(scene),
        spp,
        bounces: settings.bounces,
        seed: settings.seed,
        sampler: settings.sampler.name().into(),
    }
}

pub fn merge(parts: Vec<PathBuf>, out: PathBuf, gamma: f32) -> Result<()> {
    check_file(&out, &["exr"], "--out")?;
    if !(0.5..=4.0).contains(&gamma) {
        bail!("--gamma must be in 0.5..=4, got {gamma}");
    }
    let parts = parts
        .into_iter()
        .map(|p| Ok((p.clone(), read_part(&p)?)))
        .collect::<Result<Vec<_>>>()?;
    let (truth, provenance) = merge_parts(&parts)?;
    let png = write_truth(&out, &truth, gamma, Some(&provenance))?;
    let slices = parts[0].1.slices;
    say!(
        "wrote {} and {}: {} of {slices} slices, {} spp",
        out.display(),
        png.display(),
        parts.len(),
        truth.spp
    );
    Ok(())
}

/// The truth from `--truth` (read and checked before any rendering) or path-traced now.
fn truth_for(
    against: &AgainstTruth,
    scene: &Scene,
    settings: &Settings,
) -> Result<(TruthImage, Option<Provenance>)> {
    if let Some(path) = &against.truth_file {
        let (truth, provenance) = read_truth_for(path, scene, against.frame.quiet)?;
        match &provenance {
            Some(p) if p.bounces != settings.bounces && !against.frame.quiet => tell!(
                "warning: {} traces {} bounces, VCT {}: the difference includes the missing transport",
                path.display(),
                p.bounces,
                settings.bounces
            ),
            _ => {}
        }
        return Ok((truth, provenance));
    }
    let truth_settings = against.truth.settings(settings, settings.bounces);
    let truth = against.frame.pool()?.install(|| {
        path_trace(
            scene,
            &truth_settings,
            against.truth.time_limit,
            against.frame.quiet,
        )
    })?;
    let provenance = rendered(scene, &truth_settings, truth.spp);
    Ok((truth, Some(provenance)))
}

pub fn truth(
    mut frame: FrameArgs,
    args: TruthArgs,
    out: PathBuf,
    (slices, slice): (u32, u32),
) -> Result<()> {
    // The truth's bounces, not the VCT setting's (which allows fewer).
    let bounces = frame.bounces.take().unwrap_or(TRUTH_BOUNCES);
    check_file(&out, &["exr"], "--out")?;
    if frame.samples_per_pixel.is_some() {
        bail!("--samples-per-pixel is the VCT's supersampling; the truth's samples per pixel are --spp");
    }
    if slice >= slices {
        bail!("--slice {slice} is not below --slices {slices}");
    }
    if args.spp < slices {
        bail!(
            "--spp {} is fewer than --slices {slices}: every slice needs a sample",
            args.spp
        );
    }
    let (scene, settings) = frame.scene(None)?;
    // The deep checks (volume, degenerate-only scenes) before the long render.
    prepare(&scene, &settings)?;
    let truth_settings = TruthSettings {
        slices,
        slice,
        ..args.settings(&settings, bounces)
    };
    if slices > 1 {
        let (sums, done) = frame
            .pool()?
            .install(|| path_trace_sums(&scene, &truth_settings, args.time_limit, frame.quiet))?;
        let part = Part {
            width: scene.camera.width,
            height: scene.camera.height,
            sums,
            provenance: rendered(&scene, &truth_settings, done),
            slices,
            slice,
        };
        write_part(&out, &part)?;
        if !frame.quiet {
            tell!(
                "wrote {}: slice {slice} of {slices} ({done} spp); `conetrace merge` adds the parts up",
                out.display()
            );
        }
        return Ok(());
    }
    let image = frame
        .pool()?
        .install(|| path_trace(&scene, &truth_settings, args.time_limit, frame.quiet))?;
    let provenance = rendered(&scene, &truth_settings, image.spp);
    let png = write_truth(&out, &image, settings.gamma, Some(&provenance))?;
    if !frame.quiet {
        tell!(
            "wrote {} and {} ({} spp)",
            out.display(),
            png.display(),
            image.spp
        );
    }
    Ok(())
}

pub fn compare(against: AgainstTruth, out_dir: PathBuf) -> Result<()> {
    let frame = &against.frame;
    check_dir(&out_dir, "--out-dir")?;
    let (scene, settings) = frame.scene(None)?;
    check_metric_size(scene.camera.width, scene.camera.height)?;
    let prepared = prepare(&scene, &settings)?;
    let (truth, provenance) = truth_for(&against, &scene, &settings)?;
    let vct = frame.render_vct(&prepared)?;
    let m = metrics(&vct, &truth, settings.gamma)?;
    print_metrics(&m);
    let noise = noise_test(&vct, &truth, settings.gamma);
    match &noise {
        Some(n) => say!(
            "beyond 3σ of the truth's noise: {:.1}% of pixels",
            100.0 * n.beyond_3_sigma
        ),
        None => say!(
            "the truth has no standard-error image: differences are not tested against its noise"
        ),
    }
    // What is known of the truth: its provenance, and the file it came from.
    let made = match &provenance {
        Some(p) => format!("{} spp, {} bounces, seed {}", p.spp, p.bounces, p.seed),
        None => "provenance unknown".into(),
    };
    let truth_label = match &against.truth_file {
        Some(path) => format!(
            "{made}; from {}",
            path.file_name().unwrap_or_default().to_string_lossy()
        ),
        None => made,
    };
    let notes = format!(
        "Scene <code>{}</code>, {}³ voxels ({:?}), {}×{}.",
        escape_html(&scene.name),
        settings.resolution,
        settings.voxelize,
        scene.camera.width,
        scene.camera.height,
    );
    let off = write_report(
        &out_dir,
        &format!("VCT against path-traced truth: {}", scene.name),
        &Report {
            vct: &vct,
            truth: &truth,
            truth_label: &truth_label,
            gamma: settings.gamma,
            metrics: &m,
            noise: noise.as_ref(),
            notes: &notes,
        },
    )?;
    if let Some(off) = off {
        say!(
            "light in blocks more than {:.0}% off the truth: {:.0}% (bias.png)",
            100.0 * BIAS_TOLERANCE,
            100.0 * off
        );
    }
    say!("wrote {}", out_dir.join("index.html").display());
    Ok(())
}

pub fn sweep(against: AgainstTruth, resolutions: Vec<u32>, out_dir: PathBuf) -> Result<()> {
    let frame = &against.frame;
    check_dir(&out_dir, "--out-dir")?;
    let (scene, settings) = frame.scene(Some((320, 180)))?;
    check_metric_size(scene.camera.width, scene.camera.height)?;
    for &r in &resolutions {
        validate_resolution(r).context("--resolutions")?;
    }
    // The rest of preparation's checks do not depend on the resolution.
    prepare(&scene, &settings)?;
    let (truth, provenance) = truth_for(&against, &scene, &settings)?;
    say!("{TABLE_HEADER}");
    let rows = conetrace::sweep::sweep(
        &scene,
        &settings,
        (&truth, provenance.as_ref()),
        &resolutions,
        &out_dir,
        &|prepared| frame.render_vct(prepared),
        &mut |r, m| say!("{}", table_row(r, m)),
    )?;
    conetrace::terminal::print(false, format_args!("\n{}", targets_section(&rows)));
    say!(
        "wrote {}, {} and {}",
        out_dir.join("sweep.md").display(),
        out_dir.join("sweep.json").display(),
        out_dir.join("plot.svg").display()
    );
    Ok(())
}

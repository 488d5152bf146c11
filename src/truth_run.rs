//! `conetrace truth`'s render loop: the path tracer with a progress bar (samples per second,
//! ETA), and Ctrl-C stopping it after the current pass with what has converged.

use crate::tell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Result;

use conetrace_reference::truth::{PathTracer, PixelSums, TruthImage, TruthSettings};
use conetrace_shared::Scene;

/// Path-traces `scene` in the current rayon pool; `quiet` hides the progress and the notes.
/// With a `time_limit`, it stops at the first pass boundary after it, as Ctrl-C does.
pub fn path_trace(
    scene: &Scene,
    settings: &TruthSettings,
    time_limit: Option<Duration>,
    quiet: bool,
) -> Result<TruthImage> {
    let (sums, done) = path_trace_sums(scene, settings, time_limit, quiet)?;
    let c = &scene.camera;
    Ok(TruthImage::from_sums(c.width, c.height, &sums, done))
}

/// [`path_trace`]'s sums and samples per pixel, for the settings' slice of the samples.
pub fn path_trace_sums(
    scene: &Scene,
    settings: &TruthSettings,
    time_limit: Option<Duration>,
    quiet: bool,
) -> Result<(Vec<PixelSums>, u32)> {
    let tracer = PathTracer::new(scene)?;
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    // Only the first handler can be installed; a second truth render in one process reuses it.
    let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    // The samples of this slice: indices slice, slice + slices, … below spp.
    let slices = settings.slices.max(1);
    let planned = (settings.spp.saturating_sub(settings.slice)).div_ceil(slices);
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(planned as u64)
    };
    let pixels = (scene.camera.width * scene.camera.height) as f64;
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} spp, {msg}, ETA {eta} (Ctrl-C keeps what has converged)",
        )
        .expect("a valid template"),
    );
    if !quiet {
        tell!(
            "path tracing {}×{} at {} spp, {} bounces (Ctrl-C keeps what has converged)",
            scene.camera.width,
            scene.camera.height,
            settings.spp,
            settings.bounces
        );
    }
    let start = Instant::now();
    let out_of_time = || time_limit.is_some_and(|limit| start.elapsed() >= limit);
    let (sums, done) = tracer.render_sums(
        settings,
        &|| stop.load(Ordering::SeqCst) || out_of_time(),
        &|done| {
            bar.set_position(done as u64);
            let rate = done as f64 * pixels / start.elapsed().as_secs_f64();
            bar.set_message(format!("{:.2} M samples/s", rate / 1e6));
        },
    );
    bar.finish_and_clear();
    if done < planned && !quiet {
        let why = if out_of_time() {
            " (the time limit)"
        } else {
            ""
        };
        tell!("stopped after {done} of {planned} spp{why}");
    }
    Ok((sums, done))
}

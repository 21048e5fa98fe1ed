//! The recording stage on the free flight (`scenes/flight-undulating.toml`):
//! - first, once, the 5 s flight asked for, recorded: the line printed gives the simulated
//!   time (the flight may end early: today it tumbles and lands within a second), the steps,
//!   the file's size per simulated second and scaled to 5 s, and the stage's time per step;
//! - `flight_0.2s/simulation`: the first 0.2 s of it, the run alone;
//! - `flight_0.2s/stage_alone`: only the time spent in the recording stage over the same run
//!   (frame capture after each step, batches sent, the plots at the end, the file flushed).
//!
//! Criterion's throughput is in steps: microseconds per step = 1e6 / that; the overhead is
//! stage_alone / simulation.

use brb::output::recording::{self, Recording};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn model(duration: f64) -> brb::model::Model {
    let loaded = brb::scene::load(
        Path::new("scenes/flight-undulating.toml"),
        // The throw before the release is simulated but not recorded.
        &[
            format!("sim.duration_s={duration}"),
            "flight.throw_s=0".to_string(),
        ],
    )
    .unwrap();
    brb::scene::compile(&loaded).unwrap()
}

/// Runs `m` recorded to `path`; returns the time spent in the recording stage.
fn recorded(m: &brb::model::Model, path: &Path) -> (Duration, brb::sim::Run) {
    let opts = recording::Options {
        file: Some(path.to_path_buf()),
        ..Default::default()
    };
    let mut stage = Duration::ZERO;
    let t0 = Instant::now();
    let rec = Recording::create(&m.name, &[m], &opts).unwrap();
    let mut r = rec.recorder(0, m).unwrap();
    stage += t0.elapsed();
    let run = brb::sim::run_observed(m, |s| {
        let t = Instant::now();
        r.observe(s);
        stage += t.elapsed();
    })
    .unwrap_or_else(|(run, _)| run);
    let t = Instant::now();
    r.finish(&run).unwrap();
    rec.finish(None).unwrap();
    stage += t.elapsed();
    (stage, run)
}

fn bench_recording(c: &mut Criterion) {
    let m = model(5.0);
    let path: PathBuf = std::env::temp_dir().join(format!("brb-bench-{}.rrd", std::process::id()));
    let (stage, run) = recorded(&m, &path);
    let bytes = std::fs::metadata(&path).unwrap().len() as f64;
    let t = run.samples.last().unwrap().t;
    eprintln!(
        "flight-undulating: {t:.3} s simulated ({:?}), {} steps, {} samples; recording {:.2} MB = {:.2} MB per simulated second, {:.1} MB for 5 s; stage {:.2} us per step",
        run.end,
        run.steps,
        run.samples.len(),
        bytes / 1e6,
        bytes / 1e6 / t,
        5.0 * bytes / 1e6 / t,
        stage.as_secs_f64() * 1e6 / run.steps as f64,
    );
    let m = model(0.2);
    let (_, run) = recorded(&m, &path);
    let mut g = c.benchmark_group("flight_0.2s");
    g.sample_size(10);
    g.throughput(Throughput::Elements(run.steps as u64));
    g.bench_function("simulation", |b| b.iter(|| brb::sim::run(&m).is_ok()));
    g.bench_function("stage_alone", |b| {
        b.iter_custom(|iters| (0..iters).map(|_| recorded(&m, &path).0).sum())
    });
    g.finish();
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, bench_recording);
criterion_main!(benches);

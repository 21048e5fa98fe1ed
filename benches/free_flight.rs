//! One simulated second of free flight (flight-undulating, from release, without the hand's
//! throw before it, which adds 0.2 s of simulated time to every flight), on one core: the
//! run alone, and the run recorded to an `.rrd` file as `brb run` does by default; and the
//! same second with the single fitted factor's loads (scenes/fitted-loads/, a rigid membrane:
//! the flight scenes before the coefficients by regime), alone.
//! Criterion's throughput line reads in steps per second: microseconds per step = 1e6 / that;
//! the real-time factor = 1 s / the time per iteration.

use brb::output::recording::{self, Recording};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;

const FLIGHT_S: f64 = 1.0;

fn free_flight(c: &mut Criterion) {
    let model = flight_model("scenes/flight-undulating.toml", FLIGHT_S);
    let run = brb::sim::run(&model).map_err(|(_, e)| e).unwrap();
    // A flight that ended early would be timed over fewer simulated seconds than it says.
    assert!(run.end.is_none(), "the flight ended early: {:?}", run.end);
    let path = std::env::temp_dir().join(format!("brb-bench-flight-{}.rrd", std::process::id()));
    let mut g = c.benchmark_group("free_flight");
    g.sample_size(10);
    g.throughput(Throughput::Elements(run.steps as u64));
    g.bench_function("flight_1s", |b| {
        b.iter(|| brb::sim::run(&model).map_err(|(_, e)| e).unwrap())
    });
    g.bench_function("flight_1s_recorded", |b| {
        b.iter(|| {
            let opts = recording::Options {
                file: Some(path.clone()),
                ..Default::default()
            };
            let rec = Recording::create(&model.name, &[&model], &opts).unwrap();
            let mut r = rec.recorder(0, &model).unwrap();
            let run = recording::run(&model, &mut r).map_err(|(_, e)| e).unwrap();
            r.finish(&run).unwrap();
            rec.finish(None).unwrap();
        })
    });
    g.finish();
    let _ = std::fs::remove_file(&path);

    let fitted = flight_model("scenes/fitted-loads/flight-undulating.toml", FLIGHT_S);
    let steps = brb::sim::run(&fitted).map_err(|(_, e)| e).unwrap();
    assert!(
        steps.end.is_none(),
        "the flight ended early: {:?}",
        steps.end
    );
    let mut g = c.benchmark_group("free_flight");
    g.sample_size(10);
    g.throughput(Throughput::Elements(steps.steps as u64));
    g.bench_function("fitted_1s", |b| {
        b.iter(|| brb::sim::run(&fitted).map_err(|(_, e)| e).unwrap())
    });
    g.finish();
}

fn flight_model(scene: &str, duration: f64) -> brb::model::Model {
    let sets = [
        format!("sim.duration_s={duration}"),
        "flight.throw_s=0".to_string(),
    ];
    let loaded = brb::scene::load(Path::new(scene), &sets).unwrap();
    brb::scene::compile(&loaded).unwrap()
}

criterion_group!(benches, free_flight);
criterion_main!(benches);

//! Free flight (flight-undulating), 0.2 s from release: a whole second takes tens of seconds a
//! run, too long for criterion's ten samples on a shared machine, and the per-step cost does
//! not change along a flight. Criterion's throughput line reads in steps per second:
//! microseconds per step = 1e6 / that; the real-time factor = 0.2 s / the time per iteration.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::path::Path;

const FLIGHT_S: f64 = 0.2;

fn free_flight(c: &mut Criterion) {
    let loaded = brb::scene::load(
        Path::new("scenes/flight-undulating.toml"),
        &[format!("sim.duration_s={FLIGHT_S}")],
    )
    .unwrap();
    let model = brb::model::Model::compile(&loaded).unwrap();
    let run = brb::sim::run(&model).map_err(|(_, e)| e).unwrap();
    // A flight that ended early would be timed over fewer simulated seconds than it says.
    assert!(run.end.is_none(), "the flight ended early: {:?}", run.end);
    let mut g = c.benchmark_group("free_flight");
    g.sample_size(10);
    g.throughput(Throughput::Elements(run.steps as u64));
    g.bench_function("flight_0.2s", |b| {
        b.iter(|| brb::sim::run(&model).map_err(|(_, e)| e).unwrap())
    });
    g.finish();
}

criterion_group!(benches, free_flight);
criterion_main!(benches);

//! The same scene and settings give the same bytes: two runs of the binary, identical CSVs
//! and identical `--json` metrics apart from the wall-clock fields.
//!
//! Sweeps with 1 and 2 `--jobs` (and their merged shards): `tests/sweep.rs`. Not yet covered
//! (the command does not exist yet): compares.

mod common;

use std::path::PathBuf;

fn twice(tag: &str, scene: &str, sets: &[&str], name: &str) {
    let dir = |i: usize| -> PathBuf { common::temp_dir(&format!("determinism-{tag}-{i}")) };
    let (a, b) = (dir(1), dir(2));
    let ma = common::run_json(scene, "0.1", sets, &a, true);
    let mb = common::run_json(scene, "0.1", sets, &b, true);
    let csv_a = std::fs::read(a.join(format!("{name}.csv"))).unwrap();
    let csv_b = std::fs::read(b.join(format!("{name}.csv"))).unwrap();
    assert!(csv_a.len() > 1000, "{tag}: CSV of {} bytes", csv_a.len());
    assert!(csv_a == csv_b, "{tag}: the two runs' CSVs differ");
    assert_eq!(
        common::without_wall_clock(ma),
        common::without_wall_clock(mb),
        "{tag}: metrics differ"
    );
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn the_undulating_bench_twice_gives_identical_outputs() {
    twice(
        "bench",
        "scenes/bench-undulating.toml",
        &[],
        "bench-undulating",
    );
}

/// The free-flight scene, released with the trial's speed and pitch rate.
#[test]
fn the_undulating_flight_twice_gives_identical_outputs() {
    twice(
        "flight",
        "scenes/flight-undulating.toml",
        &[],
        "flight-undulating",
    );
}

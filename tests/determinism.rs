//! The same scene and settings give the same bytes: two runs of the binary, identical CSVs
//! and identical `--json` metrics apart from the wall-clock fields.
//!
//! Sweeps with 1 and 2 `--jobs` (and their merged shards): `tests/sweep.rs`; compares with 1
//! and 2 `--jobs`: `tests/compare.rs`.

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

/// The tests compare brb's JSON numbers exactly (an ensemble's run against the same `brb
/// run`, a fitted value against its layer read back), so JSON must read back the double that
/// was written: serde_json's default float parser may land an ulp off a 17-digit number
/// (`float_roundtrip` in Cargo.toml makes it exact). A flight's metrics, read and written
/// again, are the same text, and a number this run's pitch mean once read wrong (an ensemble
/// against `brb run` in tests/compare.rs, with the loads of a turning strip) reads right.
#[test]
fn json_numbers_read_back_as_written() {
    let out = common::temp_dir("determinism-json");
    let line = common::run_json_line(
        "scenes/turning-loads/flight-undulating.toml",
        "0.3",
        &[
            "flight.release_speed_m_s=2",
            "flight.release_pitch_rate_deg_s=0",
        ],
        &out,
        false,
    );
    let parsed: serde_json::Value = serde_json::from_str(&line).unwrap();
    assert_eq!(serde_json::to_string(&parsed).unwrap(), line);
    let once_misread = "-2.3496797660448006";
    assert_eq!(
        serde_json::from_str::<f64>(once_misread).unwrap(),
        once_misread.parse::<f64>().unwrap()
    );
    let _ = std::fs::remove_dir_all(&out);
}

//! brb builds on a patched rapier3d-f64 (patches/README.md): the multibody's mass matrix is
//! summed over each link's own and its ancestors' degrees of freedom instead of over all of
//! them. The patch must change the time a step takes, never its numbers. The references in
//! tests/data/upstream-rapier/ were written by the same brb built on the crates.io release
//! (the `[patch.crates-io]` line of Cargo.toml commented out):
//!
//! ```text
//! brb run scenes/SCENE.toml --duration 0.1 --json --no-record --out DIR
//! ```
//!
//! keeping the metrics without their wall-clock fields (`SCENE.json`) and the CSV's header and
//! last row (`SCENE-last-row.csv`). Today they agree bit for bit; the test allows 1e-12
//! relative, the room a different libm's last bit could take. A change of brb's physics moves
//! these numbers too: rewrite the references with the unpatched build when that happens.

mod common;

use std::path::Path;

/// Runs `brb run scenes/SCENE.toml --duration 0.1 --json` into a fresh folder; returns its
/// metrics and the CSV's header and last row.
fn run(scene: &str) -> (serde_json::Value, String) {
    let out = common::temp_dir(&format!("rapier-patch-{scene}"));
    let path = format!("scenes/{scene}.toml");
    let metrics = common::run_json(&path, "0.1", &[], &out, false);
    let csv = std::fs::read_to_string(out.join(format!("{scene}.csv"))).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().expect("a header");
    let last = lines.last().expect("rows");
    let _ = std::fs::remove_dir_all(&out);
    (metrics, format!("{header}\n{last}\n"))
}

fn reference(name: &str) -> String {
    let path = Path::new("tests/data/upstream-rapier").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn close(what: &str, a: f64, b: f64) {
    let same = a == b || (a.is_nan() && b.is_nan());
    assert!(
        same || (a - b).abs() <= 1e-12 * a.abs().max(b.abs()),
        "{what}: {a:e} with the patch, {b:e} upstream"
    );
}

fn same(scene: &str) {
    let (metrics, csv) = run(scene);
    let want: serde_json::Value =
        serde_json::from_str(&reference(&format!("{scene}.json"))).unwrap();
    let metrics = common::without_wall_clock(metrics);
    let (got, want) = (metrics.as_object().unwrap(), want.as_object().unwrap());
    let mut keys: Vec<_> = got.keys().collect();
    keys.sort();
    let mut wanted: Vec<_> = want.keys().collect();
    wanted.sort();
    assert_eq!(keys, wanted, "{scene}: the metrics' keys");
    let mut numbers = 0;
    for k in keys {
        match (&got[k], &want[k]) {
            (serde_json::Value::Number(a), serde_json::Value::Number(b)) => {
                close(
                    &format!("{scene}: {k}"),
                    a.as_f64().unwrap(),
                    b.as_f64().unwrap(),
                );
                numbers += 1;
            }
            (a, b) => assert_eq!(a, b, "{scene}: {k}"),
        }
    }
    assert!(numbers >= 15, "{scene}: only {numbers} numeric metrics");

    let want = reference(&format!("{scene}-last-row.csv"));
    let (got, want): (Vec<_>, Vec<_>) = (csv.lines().collect(), want.lines().collect());
    assert_eq!(got[0], want[0], "{scene}: the CSV's columns");
    let names: Vec<_> = got[0].split(',').collect();
    let (a, b): (Vec<_>, Vec<_>) = (got[1].split(',').collect(), want[1].split(',').collect());
    assert_eq!(a.len(), names.len());
    assert_eq!(b.len(), names.len());
    for ((name, a), b) in names.iter().zip(a).zip(b) {
        close(
            &format!("{scene}: {name} at 0.1 s"),
            a.parse().unwrap(),
            b.parse().unwrap(),
        );
    }
}

/// The clamped bench: the fixed-root multibody of the thorax, crank and wings.
#[test]
fn the_patched_bench_is_upstreams() {
    same("bench-fixed");
}

/// Free flight: the same tree under a six-degree-of-freedom root, every link depending on it.
#[test]
fn the_patched_flight_is_upstreams() {
    same("flight-undulating");
}

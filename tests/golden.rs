//! Golden records: the FNV-1a hashes of `sync.log` and `timeseries.csv` of four short runs,
//! pinned, so that a change of any bit of a trajectory is a decision (the hashes updated in the
//! same commit, the reason in its message), never an accident of a refactoring.
//!
//! The runs cover the integrator's free-flight forms and both modes: the active reference
//! (Craig–Bampton rotor in modal coordinates, the paper's controller in process), the same with
//! the full FE model, the stiff passive ring, and a coast-down (a varying spin: operators
//! rebuilt as Ω moves, the banded step). Each starts the unbalance at 0.05 s so that the rotor
//! strikes the ring within the run.

use std::path::Path;

#[path = "support.rs"]
#[allow(dead_code)]
mod support;
use support::{rubsim, stderr};

const SCENARIOS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios");
const SHORT: [&str; 6] =
    ["--set", "unbalance.t_on=0.05", "--set", "timing.t_end=0.6", "--set", "metrics.steady_window=0.2"];

/// FNV-1a, 64 bits (Fowler, Noll, Vo): a hash written out here, so that the pinned values
/// depend on no crate's version.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Runs `scenario` (a file of scenarios/) with the short settings and `extra` into a fresh
/// directory; returns the hashes of its sync.log and timeseries.csv.
fn hashes(name: &str, scenario: &str, extra: &[&str]) -> (u64, u64) {
    let dir = support::temp_dir("golden", name);
    let file = format!("{SCENARIOS}/{scenario}");
    let mut args = vec!["run", &file, "--out", dir.to_str().unwrap()];
    args.extend(SHORT);
    args.extend(extra);
    let o = rubsim(&args);
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    let read = |f: &str| std::fs::read(Path::new(&dir).join(f)).unwrap();
    let out = (fnv1a(&read("sync.log")), fnv1a(&read("timeseries.csv")));
    std::fs::remove_dir_all(&dir).unwrap();
    out
}

#[test]
fn the_hash_is_fnv1a() {
    // The published test vectors of FNV-1a 64.
    assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
}

#[test]
fn the_active_reference_keeps_its_bits() {
    let got = hashes("active", "active-500rpm.toml", &["--in-process"]);
    assert_eq!(got, (0x2e19_fca5_d2b9_0160, 0x9ad4_56a5_ee41_749a), "active: (sync.log, timeseries.csv) {got:#018x?}");
}

#[test]
fn the_full_fe_model_keeps_its_bits() {
    let got = hashes("full-fe", "active-500rpm.toml", &["--in-process", "--set", "reduction.kind=\"full\""]);
    assert_eq!(got, (0x5a1e_8eef_f6ab_25a3, 0xd826_07c9_6a61_fd5b), "full FE: (sync.log, timeseries.csv) {got:#018x?}");
}

#[test]
fn the_passive_reference_keeps_its_bits() {
    let got = hashes("passive", "passive-500rpm.toml", &[]);
    assert_eq!(got, (0xa5c5_7199_3bd2_1e65, 0x5139_17d6_cc20_748e), "passive: (sync.log, timeseries.csv) {got:#018x?}");
}

#[test]
fn a_coast_down_keeps_its_bits() {
    let got = hashes("coast-down", "coast-down-passive.toml", &[]);
    assert_eq!(
        got,
        (0xef43_14f3_7f73_319b, 0x4158_0642_5719_968e),
        "coast-down: (sync.log, timeseries.csv) {got:#018x?}"
    );
}

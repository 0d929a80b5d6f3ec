//! Every normal x damping combination the engine's list allows, as a user runs it: a small bed
//! prepared (the damping set at the pour's softened modulus and at the real one, as its model's
//! `Setting` says), then dropped on, with the portable kernel and with the one this CPU picks
//! (AVX-512 where it has it) giving the same bits. A model added to the list is run here
//! without a line of its own.

use assert_cmd::Command;
use std::time::Duration;

#[test]
fn every_model_combination_prepares_a_bed_and_drops_with_the_same_bits_on_both_kernels() {
    let t = tempfile::tempdir().unwrap();
    let mut ran = Vec::new();
    for normal in dem::Normal::KEYS {
        for damping in dem::Damping::KEYS {
            let sets = [
                "bed.thickness=0.006".to_string(),
                "container.radius=0.04".into(),
                format!("material.normal_model={normal}"),
                format!("material.damping_model={damping}"),
                "run.duration=0.004".into(),
            ];
            let s = sandbag::setup::scenario::Scenario::paper().with_sets(&sets);
            let refused = s.as_ref().err().map(|e| e.to_string());
            let s = s.unwrap_or_else(|_| sandbag::setup::scenario::Scenario::paper());
            let normal_model = dem::Normal::from_params(normal, &[]).and_then(Result::ok);
            if normal_model.is_some_and(|n| dem::Damping::key_fits(damping, &n) == Some(false))
                || dem::Damping::key_fits(damping, &s.normal()) == Some(false)
            {
                // Refused before anything runs, naming both keys.
                let e = refused.unwrap_or_else(|| s.validate().unwrap_err().to_string());
                assert!(
                    e.contains("material.damping_model") && e.contains(normal),
                    "{e}"
                );
                continue;
            }
            let mut series = Vec::new();
            for kernel in ["portable", "auto"] {
                let dir = t.path().join(format!("{normal}-{damping}-{kernel}"));
                let mut c = Command::cargo_bin("sandbag").unwrap();
                c.env("SANDBAG_CACHE", t.path().join(format!("cache-{kernel}")))
                    .env("DEM_KERNEL", kernel)
                    .timeout(Duration::from_secs(300))
                    .args(["run", "--quiet", "--threads", "1", "--out"])
                    .arg(&dir);
                for set in &sets {
                    c.args(["--set", set]);
                }
                let out = c.output().unwrap();
                let what = format!("{normal} + {damping}, kernel {kernel}");
                assert!(
                    out.status.success(),
                    "{what}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                let summary: serde_json::Value = serde_json::from_str(
                    &std::fs::read_to_string(dir.join("summary.json")).unwrap(),
                )
                .unwrap();
                assert_eq!(summary["bed_at_rest"], serde_json::json!(true), "{what}");
                let c0 = summary["packing_fraction_global"].as_f64().unwrap();
                assert!((0.4..0.66).contains(&c0), "{what}: C0 {c0}");
                let peak = summary["peak_bottom_force_N"].as_f64().unwrap();
                assert!(peak.is_finite() && peak > 10.0, "{what}: peak {peak}");
                series.push(std::fs::read(dir.join("timeseries.csv")).unwrap());
            }
            assert!(
                series[0] == series[1],
                "{normal} + {damping}: the kernels' time series differ"
            );
            ran.push(format!("{normal}+{damping}"));
        }
    }
    assert!(ran.len() >= 4, "{ran:?}");
}

//! `gaitlab claims` on a small file: each verdict follows from the cases' own `summary.json`
//! by the declared rule (recomputed here), a variant reaches every case, a rerun computes
//! nothing and writes the same bytes, a bad claim names the file and the claim.

use std::path::Path;

use crate::out_dir;

const TOL: f64 = 0.04;

fn write_files(dir: &Path, claims: &str) {
    std::fs::write(
        dir.join("base.toml"),
        "[gait]\nsteps = 3\n[sim]\nsettle = 0.3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("sweep.toml"),
        "name = \"clearance\"\nbase = \"base.toml\"\n[[axis]]\nkey = \"gait.h_ao\"\nvalues = [0.16, 0.22]\n",
    )
    .unwrap();
    std::fs::write(dir.join("claims.toml"), claims).unwrap();
}

const CLAIMS: &str = r#"
name = "small"
[studies]
s = { sweep = "sweep.toml" }
[[variant]]
id = "baseline"
label = "baseline"
[[variant]]
id = "w20"
label = "20 ms window"
set = { "output.peak_window_s" = 0.02 }
[[claim]]
id = "count"
figure = "Fig. 7"
paper = "a high swing needs more torque at most joints"
kind = "count_more"
quantities = ["torque"]
case = "s:c0001"
than = ["s:c0000"]
at_least = 6
[[claim]]
id = "knee"
figure = "Fig. 7"
paper = "a high swing needs more knee torque"
kind = "more"
quantities = ["torque"]
joints = ["l_knee", "r_knee"]
case = "s:c0001"
than = ["s:c0000"]
[[claim]]
id = "margin"
figure = "Fig. 5"
paper = "a positive margin"
kind = "above"
threshold = 0.0
quantities = ["min_margin_planned_m"]
case = "s:c0000"
[[claim]]
id = "smooth"
figure = "Fig. 5"
paper = "smooth"
kind = "not_compared"
why = "a property of the plan"
"#;

fn summary(out: &Path, variant: &str, case: &str) -> serde_json::Value {
    let p = out.join(format!("runs/{variant}/s/cases/{case}/summary.json"));
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// +1, 0 or −1: a above b by more than the tolerance of the larger, within, or below.
fn sign(a: f64, b: f64) -> i32 {
    let d = (a - b) / a.abs().max(b.abs());
    if d > TOL {
        1
    } else if d < -TOL {
        -1
    } else {
        0
    }
}

#[test]
fn claims_follow_from_the_cases_summaries_and_a_rerun_writes_the_same() {
    let dir = out_dir("claims_small");
    write_files(&dir, CLAIMS);
    let claims = study::Claims::from_file(&dir.join("claims.toml")).unwrap();
    let out = dir.join("out");
    let opts = study::ClaimsOptions {
        jobs: 1,
        progress: None,
        stop: None,
    };
    study::run_claims(&claims, &out, &opts).unwrap();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("claims.json")).unwrap()).unwrap();
    let verdict = |claim: &str, variant: &str, metric: &str| -> String {
        report["evaluations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["claim"] == claim && e["variant"] == variant && e["metric"] == metric)
            .unwrap_or_else(|| panic!("no evaluation {claim} {variant} {metric}"))["verdict"]
            .as_str()
            .unwrap()
            .to_string()
    };
    for (variant, window) in [("baseline", 0.01), ("w20", 0.02)] {
        let (hi, lo) = (
            summary(&out, variant, "c0001"),
            summary(&out, variant, "c0000"),
        );
        // The variant reached the cases.
        assert_eq!(hi["peak_window_s"].as_f64(), Some(window));
        for (metric, key) in [
            ("steady", "peak_torque_window_steady_nm"),
            ("whole", "peak_torque_window_nm"),
            ("raw", "peak_torque_nm"),
        ] {
            if variant != "baseline" && metric != "steady" {
                continue;
            }
            let signs: Vec<i32> = model::JOINT_NAMES
                .iter()
                .map(|j| {
                    sign(
                        hi["joints"][j][key].as_f64().unwrap(),
                        lo["joints"][j][key].as_f64().unwrap(),
                    )
                })
                .collect();
            let more = signs.iter().filter(|&&s| s == 1).count();
            let want = if more >= 6 { "agrees" } else { "disagrees" };
            assert_eq!(
                verdict("count", variant, metric),
                want,
                "{variant} {metric}"
            );
            let knees: Vec<i32> = ["l_knee", "r_knee"]
                .iter()
                .map(|j| {
                    sign(
                        hi["joints"][j][key].as_f64().unwrap(),
                        lo["joints"][j][key].as_f64().unwrap(),
                    )
                })
                .collect();
            let want = if knees.iter().all(|&s| s == 1) {
                "agrees"
            } else if knees.contains(&-1) {
                "disagrees"
            } else {
                "within_tolerance"
            };
            assert_eq!(verdict("knee", variant, metric), want, "{variant} {metric}");
        }
        let margin = lo["min_margin_planned_m"].as_f64().unwrap();
        let want = if margin > 0.0 { "agrees" } else { "disagrees" };
        assert_eq!(verdict("margin", variant, "steady"), want);
        assert_eq!(verdict("smooth", variant, "steady"), "not_compared");
    }
    // A scalar has no figure under the other metrics; steady RMS is the sizing's.
    assert_eq!(verdict("margin", "baseline", "raw"), "not_applicable");
    // Resumed: nothing is run again and the same bytes are written.
    let md = std::fs::read(out.join("claims.md")).unwrap();
    let case_summary = out.join("runs/baseline/s/cases/c0000/summary.json");
    let mtime = std::fs::metadata(&case_summary)
        .unwrap()
        .modified()
        .unwrap();
    study::run_claims(&claims, &out, &opts).unwrap();
    assert_eq!(std::fs::read(out.join("claims.md")).unwrap(), md);
    assert_eq!(
        std::fs::metadata(&case_summary)
            .unwrap()
            .modified()
            .unwrap(),
        mtime
    );
    let text = String::from_utf8(md).unwrap();
    assert!(text.contains("| count | Fig. 7 |"), "{text}");
}

#[test]
fn a_bad_claim_names_the_file_and_the_claim() {
    let dir = out_dir("claims_bad");
    for (bad, want) in [
        (
            CLAIMS.replace("case = \"s:c0001\"\nthan", "case = \"s:c0009\"\nthan"),
            "claim[0] (count): case \"s:c0009\": study s has cases c0000, c0001",
        ),
        (
            CLAIMS.replace("kind = \"more\"", "kind = \"larger\""),
            "claim[1] (knee): kind = \"larger\": one of more, count_more, similar, above, below, not_compared",
        ),
        (
            CLAIMS.replace("at_least = 6", "at_least = 13"),
            "claim[0] (count): at_least = 13: allowed 1 to 12",
        ),
        (
            CLAIMS.replace(
                "\"output.peak_window_s\" = 0.02",
                "\"output.peak_window_s\" = -1.0",
            ),
            "output.peak_window_s",
        ),
    ] {
        write_files(&dir, &bad);
        let e = study::Claims::from_file(&dir.join("claims.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{e}");
        assert!(e.contains("claims.toml") || e.contains("sweep.toml"), "{e}");
    }
}

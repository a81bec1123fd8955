//! The command line: `spw eval` op "fuzzy" (docs/eval.md) and
//! `spw fuzzy eval | show | plot`.

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::Value;

fn spw() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spw"))
}

fn fis_path() -> String {
    format!("{}/fis/self_tuning_pd.fis", env!("CARGO_MANIFEST_DIR"))
}

fn eval_lines(lines: &[String]) -> Vec<Value> {
    let mut child = spw()
        .arg("eval")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = child.stdin.take().unwrap();
        for l in lines {
            writeln!(stdin, "{l}").unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn outputs(v: &Value) -> Vec<f64> {
    v["outputs"]
        .as_array()
        .unwrap_or_else(|| panic!("no outputs in {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn eval_op_fuzzy() {
    let dir = std::env::temp_dir().join(format!("spw_fuzzy_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.fis");
    let text = std::fs::read_to_string(fis_path())
        .unwrap()
        .replace("MF3='NS':'trimf',[-3 -1 1]", "MF3='NS':'trimf',[-3 -1]");
    std::fs::write(&bad, text).unwrap();
    let replies = eval_lines(&[
        r#"{"op":"fuzzy","inputs":[0,0],"samples":0}"#.into(),
        r#"{"op":"fuzzy","inputs":[1,-0.5],"samples":0}"#.into(),
        r#"{"op":"fuzzy","inputs":[0.3,-1.2]}"#.into(),
        format!(
            r#"{{"op":"fuzzy","inputs":[0.3,-1.2],"fis":"{}"}}"#,
            fis_path()
        ),
        format!(
            r#"{{"op":"fuzzy","inputs":[0.3,-1.2],"fis":"{}","samples":101}}"#,
            fis_path()
        ),
        r#"{"op":"fuzzy","inputs":[1]}"#.into(),
        r#"{"op":"fuzzy","inputs":[1,2],"samples":1}"#.into(),
        format!(
            r#"{{"op":"fuzzy","inputs":[1,2],"fis":"{}"}}"#,
            bad.display()
        ),
        r#"{"op":"fuzzy","inputs":[1,2],"colour":"red"}"#.into(),
        r#"{"op":"fuzzy","inputs":[1,"x"]}"#.into(),
        r#"{"op":"fuzzy","inputs":[5,-7],"samples":0}"#.into(),
    ]);
    let _ = std::fs::remove_dir_all(&dir);
    let a = outputs(&replies[0]);
    assert!(
        (a[0] - 0.01).abs() < 1e-14 && (a[1] + 29.0 / 42.0).abs() < 1e-14,
        "{a:?}"
    );
    let b = outputs(&replies[1]);
    assert!(
        (b[0] + 23.0 / 1400.0).abs() < 1e-14 && b[1].abs() < 1e-14,
        "{b:?}"
    );
    // The default system and its file give the same numbers; 101 is the default.
    assert_eq!(outputs(&replies[2]), outputs(&replies[3]));
    assert_eq!(outputs(&replies[3]), outputs(&replies[4]));
    let err = |k: usize| {
        replies[k]["error"]
            .as_str()
            .unwrap_or_else(|| panic!("{}", replies[k]))
            .to_string()
    };
    assert!(
        err(5).contains("\"inputs\" must hold 2 numbers (E, EC)"),
        "{}",
        err(5)
    );
    assert!(err(6).contains("at least 2"), "{}", err(6));
    let e = err(7);
    assert!(
        e.contains("bad.fis") && e.contains("line 20") && e.contains("trimf needs 3 parameters"),
        "{e}"
    );
    assert!(err(8).contains("unknown key \"colour\""), "{}", err(8));
    assert!(err(9).contains("\"inputs\"[1]"), "{}", err(9));
    // Out of range inputs are taken as given: E = 5 is PB only, EC = -7 NB only
    // (the MF formulas beyond the range), rule PB,NB: dKp ZO, dKd PB.
    let c = outputs(&replies[10]);
    assert!(
        c[0].abs() < 1e-14 && (c[1] - 29.0 / 12.0).abs() < 1e-14,
        "{c:?}"
    );
}

#[test]
fn fuzzy_eval_and_show() {
    let out = spw()
        .args(["fuzzy", "eval", "default", "0", "0", "--samples", "0"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    let (name, value) = lines[1].split_once(" = ").unwrap();
    assert_eq!(name, "dKd");
    assert!((value.parse::<f64>().unwrap() + 29.0 / 42.0).abs() < 1e-14);
    assert!(lines[0].starts_with("dKp = "));

    let out = spw()
        .args(["fuzzy", "eval", &fis_path(), "-1.5", "2"])
        .output()
        .unwrap();
    assert!(out.status.success());

    let out = spw()
        .args(["fuzzy", "eval", "default", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("takes 2 inputs (E, EC), got 1 values"));

    let out = spw().args(["fuzzy", "show", "default"]).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("Mamdani fuzzy system 'self_tuning_pd': 2 inputs, 2 outputs, 49 rules"),
        "{text}"
    );
    assert!(
        text.contains("Output 1 'dKp' on [-0.3, 0.3], 7 terms:"),
        "{text}"
    );
    assert!(text.contains("NB       zmf[-0.3 -0.1]"), "{text}");
    assert!(
        text.contains("IF E is NB AND EC is NB THEN dKp is PB, dKd is PS (weight 1)"),
        "{text}"
    );
    assert!(
        text.contains("IF E is PB AND EC is PB THEN dKp is NB, dKd is PB (weight 1)"),
        "{text}"
    );
}

fn is_png(path: &std::path::Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89PNG\r\n\x1a\n") && b.len() > 10_000)
}

#[test]
fn fuzzy_plot_writes_figures() {
    let dir = std::env::temp_dir().join(format!("spw_fuzzy_plot_{}", std::process::id()));
    let out = spw()
        .args(["fuzzy", "plot", "default", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for stem in ["membership_functions", "surface_1_dKp", "surface_2_dKd"] {
        assert!(is_png(&dir.join(format!("{stem}.png"))), "{stem}.png");
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{stem}.svg");
    }
    // A one-input Sugeno system: no membership panels for its outputs, a curve
    // instead of a surface.
    let fis = dir.with_extension("fis");
    std::fs::write(
        &fis,
        "[System]\nName='one'\nType='sugeno'\nNumInputs=1\nNumOutputs=1\nNumRules=2\n\
         AndMethod='min'\nOrMethod='max'\nImpMethod='prod'\nAggMethod='sum'\nDefuzzMethod='wtaver'\n\
         [Input1]\nName='x'\nRange=[0 1]\nNumMFs=2\nMF1='lo':'zmf',[0 1]\nMF2='hi':'smf',[0 1]\n\
         [Output1]\nName='y'\nRange=[0 2]\nNumMFs=2\nMF1='a':'constant',[0.2]\nMF2='b':'linear',[1.5 0.1]\n\
         [Rules]\n1, 1 (1) : 1\n2, 2 (1) : 1\n",
    )
    .unwrap();
    let dir2 = dir.join("one");
    let out = spw()
        .args(["fuzzy", "plot"])
        .arg(&fis)
        .arg("--out")
        .arg(&dir2)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(is_png(&dir2.join("membership_functions.png")));
    assert!(is_png(&dir2.join("surface_1_y.png")));
    // A bad file leaves no folder behind.
    let dir3 = dir.join("bad");
    std::fs::write(&fis, "[System]\n").unwrap();
    let out = spw()
        .args(["fuzzy", "plot"])
        .arg(&fis)
        .arg("--out")
        .arg(&dir3)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(!dir3.exists());
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_file(&fis);
}

/// Any request may carry `"mechanism"` and `"model"` (docs/eval.md): the
/// fuzzy op accepts valid ones, answers as without them, and refuses bad ones.
#[test]
fn eval_fuzzy_accepts_the_common_keys() {
    let r = eval_lines(&[
        r#"{"op":"fuzzy","inputs":[0.5,-1.0]}"#.to_string(),
        r#"{"op":"fuzzy","inputs":[0.5,-1.0],"mechanism":{"platform_mass":0.1},"model":"lumped"}"#
            .to_string(),
        r#"{"op":"fuzzy","inputs":[0.5,-1.0],"model":"exact"}"#.to_string(),
        r#"{"op":"fuzzy","inputs":[0.5,-1.0],"mechanism":{"mass":1}}"#.to_string(),
    ]);
    assert_eq!(outputs(&r[0]), outputs(&r[1]));
    assert!(
        r[2]["error"]
            .as_str()
            .unwrap()
            .contains("\"model\" must be"),
        "{}",
        r[2]
    );
    assert!(
        r[3]["error"]
            .as_str()
            .unwrap()
            .contains("unknown field `mass`"),
        "{}",
        r[3]
    );
}

fn tipper_path() -> String {
    format!("{}/fis/tipper.fis", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn fuzzy_eval_json_and_out_of_range_warnings() {
    let out = spw()
        .args(["fuzzy", "eval", &tipper_path(), "11", "-1", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["warnings"].as_array().unwrap().len(), 2, "{v}");
    assert!(
        v["warnings"][0]
            .as_str()
            .unwrap()
            .contains("input 1 'service' expects a value in range [0 10]")
    );
    let y = v["outputs"]["tip"].as_f64().unwrap();
    assert_eq!(v["values"][0].as_f64().unwrap(), y);
    // Text mode: the same number, each warning once on standard error.
    let out = spw()
        .args(["fuzzy", "eval", &tipper_path(), "11", "-1"])
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.matches("warning: input 1").count(), 1, "{err}");
    assert_eq!(err.matches("warning: input 2").count(), 1, "{err}");
    assert_eq!(
        String::from_utf8(out.stdout).unwrap().trim(),
        format!("tip = {y}")
    );
    // In range: no warning.
    let out = spw()
        .args(["fuzzy", "eval", &tipper_path(), "2", "1"])
        .output()
        .unwrap();
    assert!(out.stderr.is_empty());
}

#[test]
fn fuzzy_rules_as_text_json_and_figure() {
    let out = spw()
        .args(["fuzzy", "rules", &tipper_path(), "2", "1", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let rules = v["rules"].as_array().unwrap();
    assert_eq!(rules.len(), 3);
    // Rule 1 is "poor OR rancid": food 1 is fully rancid.
    assert_eq!(rules[0]["firing"].as_f64().unwrap(), 1.0);
    assert_eq!(rules[1]["antecedents"][1], Value::Null);
    let o = &v["outputs"][0];
    assert_eq!(o["x"].as_array().unwrap().len(), 101);
    assert_eq!(o["aggregate"].as_array().unwrap().len(), 101);
    assert!((o["value"].as_f64().unwrap() - 7.0169).abs() < 5e-5);
    let dir = std::env::temp_dir().join(format!("spw_fuzzy_rules_{}", std::process::id()));
    let out = spw()
        .args(["fuzzy", "rules", &tipper_path(), "2", "1", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("rule   1: degrees [0.4111 1.0000] firing 1.000000"),
        "{text}"
    );
    for f in ["rules.png", "rules.svg"] {
        assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 1000, "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fuzzy_surface_writes_a_3d_figure_per_output() {
    let dir = std::env::temp_dir().join(format!("spw_fuzzy_surface_{}", std::process::id()));
    let out = spw()
        .args(["fuzzy", "surface", "default", "--grid", "15", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "surface3d_1_dKp.png",
        "surface3d_1_dKp.svg",
        "surface3d_2_dKd.png",
        "surface3d_2_dKd.svg",
    ] {
        assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 1000, "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    // One input: refused with a reason.
    let one = spw()
        .args([
            "fuzzy",
            "surface",
            &format!("{}/fis/mom3.fis", env!("CARGO_MANIFEST_DIR")),
        ])
        .output()
        .unwrap();
    assert!(!one.status.success());
    assert!(String::from_utf8_lossy(&one.stderr).contains("a surface needs two"));
}

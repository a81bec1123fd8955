//! `spw eval` (issue 9, items 2 to 4): each case as it was reported, run
//! through the binary, with the exact reply checked.

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

use serde_json::{Value, json};
use spw::fuzzy::{CompiledSystem, Resolution, read_fis};

use crate::eval::spw_eval_limited;

/// `spw eval` with its standard input and output, for a test that talks to
/// it line by line.
fn interactive_eval() -> (Child, ChildStdin, BufReader<ChildStdout>) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_spw"))
        .arg("eval")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let stdin = child.stdin.take().unwrap();
    let stdout = BufReader::new(child.stdout.take().unwrap());
    (child, stdin, stdout)
}

fn eval_lines(input: &[u8]) -> Vec<String> {
    let (replies, stderr, status) = spw_eval_limited(input, 100);
    assert_eq!(status, Some(0), "{stderr}");
    assert_eq!(stderr, "");
    replies.iter().map(Value::to_string).collect()
}

#[test]
fn eval_ended_at_an_invalid_utf8_line() {
    let r =
        eval_lines(b"{\"op\":\"ik\",\"p\":[0,0,0.1]}\n\xff\n{\"op\":\"fk\",\"q\":[0.4,0.5,0.6]}\n");
    assert_eq!(r.len(), 3, "{r:?}");
    assert_eq!(
        r[0],
        r#"{"q":[0.5235987755982987,0.5235987755982987,0.5235987755982987]}"#
    );
    assert_eq!(r[1], r#"{"error":"line 2: not valid UTF-8"}"#);
    assert!(r[2].starts_with(r#"{"R":[["#), "{}", r[2]);
}

#[test]
fn eval_answered_a_blank_line_with_an_error() {
    let r = eval_lines(b"\n{\"op\":\"ik\",\"p\":[0,0,0.1]}\n\n\n{\"op\":\"ik\"}\n");
    assert_eq!(
        r,
        [
            r#"{"q":[0.5235987755982987,0.5235987755982987,0.5235987755982987]}"#,
            r#"{"error":"line 5: missing \"p\""}"#
        ]
    );
}

#[test]
fn eval_refused_an_id() {
    let r = eval_lines(
        b"{\"op\":\"ik\",\"p\":[0,0,0.1],\"id\":\"a-1\"}\n{\"id\":[2,{\"k\":null}],\"op\":\"ik\",\"p\":[0,0,1]}\n",
    );
    assert_eq!(
        r[0],
        r#"{"id":"a-1","q":[0.5235987755982987,0.5235987755982987,0.5235987755982987]}"#
    );
    let second: Value = serde_json::from_str(&r[1]).unwrap();
    assert_eq!(second["id"], json!([2, {"k": null}]));
    assert!(
        second["error"]
            .as_str()
            .unwrap()
            .starts_with("line 2: unreachable point"),
        "{second}"
    );
}

#[test]
fn eval_took_the_last_of_duplicate_keys() {
    let r = eval_lines(
        b"{\"op\":\"ik\",\"p\":[0,0,0.1],\"p\":[0,0,0.09]}\n{\"op\":\"fk\",\"op\":\"ik\",\"p\":[0,0,0.1]}\n",
    );
    assert_eq!(
        r,
        [
            r#"{"error":"line 1: duplicate key \"p\" at column 28: each key may appear once in an object"}"#,
            r#"{"error":"line 2: duplicate key \"op\" at column 15: each key may appear once in an object"}"#
        ]
    );
}

/// 10 lines with 10 sample counts peaked at 12 GB; now each is refused at
/// once and the process stays within 100 MB (run under `ulimit -v`).
#[test]
fn eval_memory_grew_with_each_fuzzy_sample_count() {
    let input: String = (0..10)
        .map(|i| {
            format!(
                "{{\"op\":\"fuzzy\",\"inputs\":[0.5,0.5],\"samples\":{}}}\n",
                9_000_000 + i
            )
        })
        .collect();
    let r = eval_lines(input.as_bytes());
    assert_eq!(r.len(), 10);
    for (i, reply) in r.iter().enumerate() {
        assert_eq!(
            *reply,
            format!(
                r#"{{"error":"line {}: \"samples\": at most 100000 sample points, got {} (0 gives the exact continuous result)"}}"#,
                i + 1,
                9_000_000 + i
            )
        );
    }
}

/// A `.fis` file changed behind a running `spw eval` while keeping its size
/// and modification time (`cp -p`, `rsync -t`, coarse timestamps) was
/// answered with the old system.
#[test]
fn eval_answered_with_a_stale_fis_file_of_same_size_and_time() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("regression_eval_stale");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pd.fis");
    let original = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fis/self_tuning_pd.fis"
    ))
    .unwrap();
    let changed = original.replacen("Range=[-0.3 0.3]", "Range=[-0.4 0.4]", 1);
    assert_ne!(changed, original);
    assert_eq!(changed.len(), original.len());
    std::fs::write(&path, &original).unwrap();
    let mtime = std::fs::metadata(&path).unwrap().modified().unwrap();

    let (mut child, mut stdin, mut stdout) = interactive_eval();
    let line = format!(
        "{{\"op\":\"fuzzy\",\"inputs\":[1.2,-0.4],\"fis\":\"{}\"}}\n",
        path.display()
    );
    let mut ask = || {
        stdin.write_all(line.as_bytes()).unwrap();
        stdin.flush().unwrap();
        let mut reply = String::new();
        stdout.read_line(&mut reply).unwrap();
        let v: Value = serde_json::from_str(&reply).unwrap();
        v["outputs"]
            .as_array()
            .unwrap_or_else(|| panic!("{v}"))
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect::<Vec<f64>>()
    };
    let expect = |text: &str| {
        CompiledSystem::new(&read_fis(text).unwrap(), Resolution::default())
            .unwrap()
            .eval(&[1.2, -0.4])
            .unwrap()
    };
    assert_eq!(ask(), expect(&original));
    std::fs::write(&path, &changed).unwrap();
    std::fs::File::options()
        .write(true)
        .open(&path)
        .unwrap()
        .set_modified(mtime)
        .unwrap();
    assert_eq!(std::fs::metadata(&path).unwrap().modified().unwrap(), mtime);
    let now = ask();
    assert_eq!(now, expect(&changed));
    assert_ne!(now, expect(&original));
    drop(stdin);
    assert!(child.wait().unwrap().success());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The memory test under a 100 MB `ulimit -v` failed one run in 20 to 40
/// ("memory allocation of 5599944 bytes failed"): the Ctrl-C handler's
/// thread, started for every command, made glibc reserve a second 64 MB
/// malloc arena (address space, counted by the limit) whenever it allocated
/// before the cache had filled. `spw eval` writes no file and needs no
/// handler: it runs on one thread, and its address space stays far below
/// the limit.
#[test]
fn eval_memory_test_failed_when_the_signal_thread_took_a_64_mb_arena() {
    let (mut child, mut stdin, mut stdout) = interactive_eval();
    stdin
        .write_all(b"{\"op\":\"fuzzy\",\"inputs\":[0.5,0.5],\"samples\":100000}\n")
        .unwrap();
    stdin.flush().unwrap();
    let mut reply = String::new();
    stdout.read_line(&mut reply).unwrap();
    assert!(reply.starts_with("{\"outputs\":["), "{reply}");
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap();
    drop(stdin);
    assert!(child.wait().unwrap().success());
    let field = |name: &str| -> u64 {
        let line = status
            .lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("{name} in /proc/PID/status:\n{status}"));
        line[name.len()..]
            .trim()
            .trim_end_matches(" kB")
            .parse()
            .unwrap()
    };
    assert_eq!(field("Threads:"), 1, "{status}");
    // The binary, its libraries, the stack and one 100,000-sample system:
    // about 30 MB (146 MB with the second arena).
    assert!(field("VmPeak:") < 60 << 10, "{status}");
}

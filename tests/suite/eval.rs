//! `spw::eval`, the model behind `spw eval` (docs/eval.md): the stream
//! contract (one reply per non-blank line, in order, whatever the bytes), the
//! `"id"` and `"warnings"` of replies, the bounded fuzzy cache, and memory
//! under 100 MB on hostile input (the binary run under `ulimit -v`). Property
//! tests feed random bytes and random JSON; the regression module pins the
//! defects found once.

use std::io::Write;
use std::process::{Command, Stdio};

use proptest::prelude::*;
use serde_json::{Value, json};
use spw::eval::{CACHE_BYTES, CACHE_ENTRIES, MAX_LINE_BYTES, Session, serve};
use spw::fuzzy::{CompiledSystem, Resolution, default_self_tuning};

/// The replies of one in-process stream.
pub fn replies(input: &[u8]) -> Vec<Value> {
    let mut out = Vec::new();
    serve(input, &mut out).expect("in-memory streams do not fail");
    String::from_utf8(out)
        .expect("replies are UTF-8")
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect()
}

/// What `spw eval` printed for `input`, run under an address-space limit of
/// `limit_mb` (a bound on its memory, stricter than the resident size).
pub fn spw_eval_limited(input: &[u8], limit_mb: u64) -> (Vec<Value>, String, Option<i32>) {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {}; exec \"$0\" eval", limit_mb * 1024))
        .arg(env!("CARGO_BIN_EXE_spw"))
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("running spw eval under sh");
    let mut stdin = child.stdin.take().unwrap();
    let data = input.to_vec();
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(&data);
    });
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap();
    let replies = String::from_utf8(o.stdout)
        .expect("UTF-8 replies")
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect();
    (
        replies,
        String::from_utf8_lossy(&o.stderr).into_owned(),
        o.status.code(),
    )
}

fn error(reply: &Value) -> &str {
    reply["error"]
        .as_str()
        .unwrap_or_else(|| panic!("not an error: {reply}"))
}

fn outputs(v: &Value) -> Vec<f64> {
    v["outputs"]
        .as_array()
        .unwrap_or_else(|| panic!("no outputs in {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The default system's outputs at `inputs`, compiled afresh.
fn fresh(inputs: [f64; 2], samples: usize) -> Vec<f64> {
    let sys = CompiledSystem::new(
        &default_self_tuning(),
        Resolution::from_samples(samples).unwrap(),
    )
    .unwrap();
    sys.eval(&inputs).unwrap()
}

#[test]
fn blank_lines_get_no_reply_and_lines_keep_their_numbers() {
    let r = replies(b"\n   \n\t\r\n{\"op\":\"nope\"}\r\n\n{\"op\":\"ik\",\"p\":[0,0,0.1]}");
    assert_eq!(r.len(), 2, "{r:?}");
    assert!(
        error(&r[0]).starts_with("line 4: unknown op \"nope\""),
        "{}",
        r[0]
    );
    assert!(r[1]["q"].is_array(), "{}", r[1]);
}

#[test]
fn any_json_id_comes_back_in_its_reply() {
    let ids = [
        json!(0),
        json!(-7),
        json!(1.5),
        json!("req-1"),
        json!(null),
        json!(true),
        json!([1, "two", null]),
        json!({"client": "notebook", "seq": 12}),
    ];
    let mut input = String::new();
    for id in &ids {
        input.push_str(&format!("{{\"id\":{id},\"op\":\"ik\",\"p\":[0,0,0.1]}}\n"));
        input.push_str(&format!("{{\"op\":\"ik\",\"p\":[0,0,0.3],\"id\":{id}}}\n"));
    }
    let r = replies(input.as_bytes());
    assert_eq!(r.len(), 2 * ids.len());
    for (k, id) in ids.iter().enumerate() {
        let (good, bad) = (&r[2 * k], &r[2 * k + 1]);
        assert_eq!(good["id"], *id, "{good}");
        assert_eq!(good.as_object().unwrap().len(), 2, "{good}");
        assert!(good["q"].is_array());
        assert_eq!(bad["id"], *id, "{bad}");
        assert!(error(bad).contains("unreachable point"), "{bad}");
        assert_eq!(bad.as_object().unwrap().len(), 2, "{bad}");
    }
    // A line that is not JSON has no id to echo.
    let r = replies(b"{\"id\":3,\"op\":\n");
    assert_eq!(r[0].as_object().unwrap().len(), 1, "{}", r[0]);
}

#[test]
fn duplicate_keys_are_refused_at_any_depth() {
    let r = replies(
        b"{\"op\":\"ik\",\"p\":[0,0,0.1],\"p\":[0,0,0.09]}\n\
          {\"op\":\"ik\",\"p\":[0,0,0.1],\"mechanism\":{\"gravity\":9.81,\"gravity\":0}}\n\
          {\"op\":\"ik\",\"p\":[0,0,0.1],\"id\":{\"a\":1,\"a\":2}}\n\
          {\"op\":\"ik\",\"p\":[0,0,0.1],\"mechanism\":{\"gravity\":9.81}}\n",
    );
    assert_eq!(
        error(&r[0]),
        "line 1: duplicate key \"p\" at column 28: each key may appear once in an object"
    );
    assert!(
        error(&r[1]).starts_with("line 2: duplicate key \"gravity\" at column"),
        "{}",
        r[1]
    );
    assert!(
        error(&r[2]).starts_with("line 3: duplicate key \"a\""),
        "{}",
        r[2]
    );
    assert!(r[3]["q"].is_array(), "{}", r[3]);
}

#[test]
fn a_line_longer_than_the_limit_is_skipped_with_an_error() {
    let mut input = Vec::new();
    input.extend_from_slice(b"{\"op\":\"ik\",\"p\":[");
    input.resize(MAX_LINE_BYTES + 10, b'0');
    input.extend_from_slice(b"]}\n{\"op\":\"fk\",\"q\":[0.4,0.5,0.6]}\n");
    let r = replies(&input);
    assert_eq!(r.len(), 2);
    assert_eq!(
        error(&r[0]),
        format!(
            "line 1: the line holds {} bytes, more than the {MAX_LINE_BYTES} a request may have; skipped",
            MAX_LINE_BYTES + 12
        )
    );
    assert!(r[1]["p"].is_array(), "{}", r[1]);
    // exactly at the limit the line is read (and here refused for what it says)
    let mut at = b"{\"op\":\"ik\",\"p\":[0,0,0.1],\"pad\":\"".to_vec();
    at.resize(MAX_LINE_BYTES - 2, b'x');
    at.extend_from_slice(b"\"}");
    let r = replies(&at);
    assert!(
        error(&r[0]).starts_with("line 1: unknown key \"pad\""),
        "{}",
        r[0]
    );
}

#[test]
fn messages_quote_long_values_as_short_excerpts() {
    let long = "x".repeat(200_000);
    let lines = [
        format!("{{\"op\":\"{long}\"}}"),
        format!("{{\"op\":\"ik\",\"p\":\"{long}\"}}"),
        format!("{{\"op\":\"ik\",\"p\":[0,0,0.1],\"{long}\":1}}"),
        format!("{{\"op\":\"ik\",\"p\":[0,0,0.1],\"mechanism\":{{\"gravity\":\"{long}\"}}}}"),
        format!("{{\"op\":\"ik\",\"p\":[0,0,0.1],\"mechanism\":{{\"{long}\":1}}}}"),
        format!("{{\"op\":\"fuzzy\",\"inputs\":[0,0],\"fis\":\"{long}\"}}"),
        format!("{{\"op\":\"ik\",\"p\":[0,0,0.1],\"mode\":\"{long}\"}}"),
        format!("{{\"op\":\"ik\",\"p\":[{}]}}", vec!["1"; 50_000].join(",")),
    ];
    let r = replies(lines.join("\n").as_bytes());
    assert_eq!(r.len(), lines.len());
    for (k, reply) in r.iter().enumerate() {
        let e = error(reply);
        assert!(e.len() < 500, "line {}: {} characters: {e}", k + 1, e.len());
        assert!(e.starts_with(&format!("line {}: ", k + 1)), "{e}");
    }
    assert!(
        error(&r[0]).contains("xxx... (200000 characters)"),
        "{}",
        r[0]
    );
    assert!(error(&r[3]).contains("gravity"), "{}", r[3]);
    assert!(
        error(&r[7]).contains("must hold 3 numbers, got 50000"),
        "{}",
        r[7]
    );
}

#[test]
fn fuzzy_replies_warn_of_inputs_outside_their_range() {
    let r = replies(
        b"{\"op\":\"fuzzy\",\"inputs\":[0.5,-1]}\n{\"op\":\"fuzzy\",\"inputs\":[5,-7],\"id\":1}\n",
    );
    assert_eq!(r[0].as_object().unwrap().len(), 1, "{}", r[0]);
    assert_eq!(
        r[1]["warnings"],
        json!([
            "input 'E' = 5 is outside its range [-3, 3]; used as given, as MATLAB's evalfis does",
            "input 'EC' = -7 is outside its range [-3, 3]; used as given, as MATLAB's evalfis does"
        ])
    );
    assert_eq!(outputs(&r[1]), fresh([5.0, -7.0], 101));
    assert_eq!(r[1]["id"], json!(1));
}

/// More sample counts than the cache holds, then the first ones again: every
/// answer is that of a freshly compiled system, and the cache never holds
/// more than its bound.
#[test]
fn the_fuzzy_cache_is_bounded_and_least_recently_used_goes_first() {
    let mut s = Session::new();
    let counts: Vec<usize> = (2..2 + CACHE_ENTRIES + 8).chain(2..12).collect();
    for (k, &n) in counts.iter().enumerate() {
        let line = format!("{{\"op\":\"fuzzy\",\"inputs\":[0.7,-0.4],\"samples\":{n}}}");
        let reply = s.reply(line.as_bytes(), k as u64 + 1).unwrap();
        assert_eq!(outputs(&reply), fresh([0.7, -0.4], n), "samples {n}");
        assert!(s.fuzzy_cache().len() <= CACHE_ENTRIES);
    }
    assert_eq!(s.fuzzy_cache().len(), CACHE_ENTRIES);
    // Large tables: the byte budget, not the count, bounds the cache.
    for n in 0..12u64 {
        let line = format!(
            "{{\"op\":\"fuzzy\",\"inputs\":[0.7,-0.4],\"samples\":{}}}",
            100_000 - n
        );
        let reply = s.reply(line.as_bytes(), 1).unwrap();
        assert!(reply["outputs"].is_array(), "{reply}");
        assert!(s.fuzzy_cache().bytes() <= CACHE_BYTES);
    }
    assert!(s.fuzzy_cache().len() < 6, "{}", s.fuzzy_cache().len());
}

/// A system whose compiled form would exceed the budget is refused before it
/// is built: 3000 rules with sum aggregation need a 72 MB exact-mode scratch.
#[test]
fn a_fuzzy_system_too_large_for_the_cache_is_an_error() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("eval_large_fis");
    std::fs::create_dir_all(&dir).unwrap();
    let mut sys = default_self_tuning();
    sys.agg_method = spw::fuzzy::AggMethod::Sum;
    let rules = sys.rules.clone();
    while sys.rules.len() < 3000 {
        sys.rules.extend(rules.iter().cloned());
    }
    let path = dir.join("big.fis");
    std::fs::write(&path, spw::fuzzy::write_fis(&sys)).unwrap();
    let line = format!(
        "{{\"op\":\"fuzzy\",\"inputs\":[0,0],\"fis\":\"{}\"}}\n",
        path.display()
    );
    let (r, stderr, status) = spw_eval_limited(line.as_bytes(), 100);
    assert_eq!(status, Some(0), "{stderr}");
    let e = error(&r[0]);
    assert!(
        e.contains("big.fis") && e.contains("MB; spw eval keeps at most 32 MB of fuzzy systems"),
        "{e}"
    );
}

/// Hostile input of every kind through the real binary, under a 100 MB
/// address-space limit: it answers every line and exits 0.
#[test]
fn memory_stays_under_100_mb_on_hostile_input() {
    let mut input = Vec::new();
    let mut expected = 0;
    for i in 0..10 {
        input.extend_from_slice(
            format!(
                "{{\"op\":\"fuzzy\",\"inputs\":[0.5,0.5],\"samples\":{}}}\n",
                9_000_000 + i
            )
            .as_bytes(),
        );
        expected += 1;
    }
    for i in 0..40 {
        input.extend_from_slice(
            format!(
                "{{\"op\":\"fuzzy\",\"inputs\":[0.5,0.5],\"samples\":{}}}\n",
                100_000 - i
            )
            .as_bytes(),
        );
        expected += 1;
    }
    // the longest line allowed, all numbers (the largest JSON tree)
    let mut big = b"{\"op\":\"fk\",\"q\":[0".to_vec();
    while big.len() < MAX_LINE_BYTES - 4 {
        big.extend_from_slice(b",0");
    }
    big.extend_from_slice(b"]}\n");
    input.extend_from_slice(&big);
    expected += 1;
    // and far longer ones, without a newline until the end
    input.extend(std::iter::repeat_n(b'[', 50 << 20));
    input.push(b'\n');
    expected += 1;
    input.extend_from_slice(b"{\"op\":\"ik\",\"p\":[0,0,0.1]}");
    expected += 1;
    let (r, stderr, status) = spw_eval_limited(&input, 100);
    assert_eq!(status, Some(0), "{stderr}");
    assert_eq!(r.len(), expected);
    for reply in &r[..10] {
        assert!(
            error(reply).contains("at most 100000 sample points"),
            "{reply}"
        );
    }
    for reply in &r[10..50] {
        assert!(reply["outputs"].is_array(), "{reply}");
    }
    assert!(error(&r[50]).contains("must hold 3 numbers"), "{}", r[50]);
    assert!(error(&r[51]).contains("more than the"), "{}", r[51]);
    assert!(r[52]["q"].is_array());
}

// ---------------------------------------------------------------- properties

/// A request line as a client might send it, well-formed or not.
fn request() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(|x| json!(x)),
        (-1.0f64..1.0).prop_map(|x| json!(x)),
        any::<i64>().prop_map(|x| json!(x)),
    ];
    let vector = prop::collection::vec(number.clone(), 0..5).prop_map(Value::Array);
    let scalar = prop_oneof![
        number,
        "[a-z_]{0,8}".prop_map(Value::String),
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
    ];
    let op = prop_oneof![
        Just("ik"),
        Just("fk"),
        Just("jacobian"),
        Just("dynamics"),
        Just("forward_dynamics"),
        Just("energy"),
        Just("fuzzy"),
        Just("bogus"),
    ];
    let key = prop_oneof![
        Just("p"),
        Just("q"),
        Just("qd"),
        Just("tau"),
        Just("inputs"),
        Just("samples"),
        Just("model"),
        Just("mode"),
        Just("mechanism"),
        Just("fis"),
        Just("zzz"),
    ];
    let value = prop_oneof![
        vector,
        scalar,
        prop::collection::btree_map("[a-z_]{1,14}", -1.0f64..1.0, 0..3).prop_map(|m| json!(m)),
        Just(json!({"master_mass": 0.05, "gravity": 0})),
        Just(json!("lumped")),
        Just(json!(7)),
    ];
    (op, prop::collection::vec((key, value), 0..5)).prop_map(|(op, kv)| {
        let mut s = format!("{{\"op\":\"{op}\"");
        for (k, v) in kv {
            s.push_str(&format!(",\"{k}\":{v}"));
        }
        s.push('}');
        s
    })
}

/// Random bytes or a request, perhaps damaged.
fn line() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..80),
        request().prop_map(String::into_bytes),
        (request(), any::<usize>(), any::<u8>()).prop_map(|(r, at, b)| {
            let mut bytes = r.into_bytes();
            let at = at % bytes.len();
            bytes[at] = b;
            bytes
        }),
        (request(), any::<usize>()).prop_map(|(r, at)| {
            let mut bytes = r.into_bytes();
            bytes.truncate(at % (bytes.len() + 1));
            bytes
        }),
        Just(Vec::new()),
        Just(b"  \t".to_vec()),
    ]
}

fn is_blank(line: &[u8]) -> bool {
    let line = line.strip_suffix(b"\r").unwrap_or(line);
    line.iter().all(u8::is_ascii_whitespace)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// One reply per non-blank line, in order (each line is tagged by an id
    /// or, when it cannot carry one, known by the line number of its error),
    /// each an object that is either an error or a result, never both.
    #[test]
    fn one_reply_per_non_blank_line_in_order(lines in prop::collection::vec(line(), 0..24)) {
        let mut input = Vec::new();
        let mut expected = Vec::new();
        for (k, mut l) in lines.into_iter().enumerate() {
            l.retain(|&b| b != b'\n');
            if !is_blank(&l) {
                expected.push(k + 1);
            }
            input.extend_from_slice(&l);
            input.push(b'\n');
        }
        let r = replies(&input);
        prop_assert_eq!(r.len(), expected.len());
        for (reply, number) in r.iter().zip(&expected) {
            let o = reply.as_object().expect("an object");
            prop_assert!(!o.is_empty());
            if let Some(e) = o.get("error") {
                let e = e.as_str().expect("a message");
                let prefix = format!("line {number}: ");
                prop_assert!(e.starts_with(&prefix), "{}", e);
                prop_assert!(e.len() > prefix.len() && e.len() < 600, "{}", e);
                prop_assert!(o.keys().all(|k| k == "error" || k == "id"), "{}", reply);
            }
        }
    }

    /// Every valid request tagged with its index comes back with it, in order.
    #[test]
    fn ids_follow_their_requests(reqs in prop::collection::vec(request(), 1..20)) {
        let input: String = reqs
            .iter()
            .enumerate()
            .map(|(k, r)| format!("{{\"id\":{k},{}\n", &r[1..]))
            .collect();
        let r = replies(input.as_bytes());
        prop_assert_eq!(r.len(), reqs.len());
        for (k, reply) in r.iter().enumerate() {
            // a request that repeats "id" through its random keys is refused
            // before its id is known; all others carry it
            match reply.get("id") {
                Some(id) => prop_assert_eq!(id, &json!(k)),
                None => prop_assert!(error(reply).contains("duplicate key"), "{}", reply),
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// The same through the binary, under a 100 MB address-space limit: no
    /// panic, no abort, one reply per non-blank line.
    #[test]
    fn the_binary_answers_random_streams_within_100_mb(
        lines in prop::collection::vec(line(), 200..400)
    ) {
        let mut input = Vec::new();
        let mut expected = 0;
        for mut l in lines {
            l.retain(|&b| b != b'\n');
            if !is_blank(&l) {
                expected += 1;
            }
            input.extend_from_slice(&l);
            input.push(b'\n');
        }
        let (r, stderr, status) = spw_eval_limited(&input, 100);
        prop_assert_eq!(status, Some(0), "{}", stderr);
        prop_assert_eq!(stderr, "");
        prop_assert_eq!(r.len(), expected);
    }
}

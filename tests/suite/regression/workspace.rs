//! `spw workspace` (issue 9, item 5): sizes checked before anything is
//! allocated, and the grid streamed rather than held.

use std::process::Command;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir =
        std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("regression_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `spw workspace` under an address-space limit of `limit_mb`.
fn workspace_limited(args: &[&str], limit_mb: u64) -> std::process::Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {}; exec \"$0\" workspace \"$@\"",
            limit_mb * 1024
        ))
        .arg(env!("CARGO_BIN_EXE_spw"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .unwrap()
}

#[test]
fn workspace_points_1000_tried_to_allocate_48_gb_and_aborted() {
    let dir = scratch("workspace_1000");
    let out = dir.join("ws.csv");
    let o = workspace_limited(&["--points", "1000", "--out", out.to_str().unwrap()], 100);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr),
        "error: --points 1000 asks for 1000^3 = 1.000e9 grid points (about 75 GB of CSV); \
         at most 100000000 (464^3): use --points 464 or fewer\n"
    );
    assert!(o.stdout.is_empty());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

/// The grid and its CSV were held in memory (3.8 GB at `--points 300`): a
/// million points now run within 50 MB of address space.
#[test]
fn workspace_held_the_whole_grid_and_its_csv_in_memory() {
    let dir = scratch("workspace_stream");
    let out = dir.join("ws.csv");
    let o = workspace_limited(&["--points", "100", "--out", out.to_str().unwrap()], 50);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert_eq!(stderr, "", "no progress bar when stderr is not a terminal");
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("reachable points: ") && text.contains(" of 1000000 -> volume"),
        "{text}"
    );
    let csv = std::fs::read(&out).unwrap();
    assert_eq!(csv.iter().filter(|&&b| b == b'\n').count(), 1_000_001);
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    // The CSV, its 3D view (decimated: it too fits in the 50 MB) and its
    // static figures (two projections of the grid, not the grid).
    assert_eq!(
        names,
        [
            "ws.csv",
            "ws.html",
            "ws_side.png",
            "ws_side.svg",
            "ws_top.png",
            "ws_top.svg"
        ]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

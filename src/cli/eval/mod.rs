//! `spw eval`: the JSON Lines interface (docs/eval.md), a shell over [`spw::eval`].

use std::io::ErrorKind;

use spw::eval::{StreamError, serve};

/// Answers standard input on standard output until the input ends; fails only
/// if standard input cannot be read. A reader that closed the pipe early has
/// all it wanted.
pub fn run() -> anyhow::Result<()> {
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    match serve(stdin.lock(), stdout.lock()) {
        Err(StreamError::Output(e)) if e.kind() == ErrorKind::BrokenPipe => Ok(()),
        result => Ok(result?),
    }
}

//! Report text to standard output that survives a reader closing the pipe early
//! (`pirate scenario show … | head`): the rest is dropped, and the command goes on (a table
//! still writes its `--out` file) instead of panicking as `print!` does.

use std::io::{self, Write};

/// Writes `text` to standard output and flushes it; a closed pipe is not an error.
pub fn emit(text: &str) -> io::Result<()> {
    emit_to(&mut io::stdout().lock(), text)
}

/// Writes `text` to `w` and flushes it; [`io::ErrorKind::BrokenPipe`] is not an error.
fn emit_to(w: &mut impl Write, text: &str) -> io::Result<()> {
    match w.write_all(text.as_bytes()).and_then(|()| w.flush()) {
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that fails every write with `kind`.
    struct Failing(io::ErrorKind);

    impl Write for Failing {
        fn write(&mut self, _: &[u8]) -> io::Result<usize> {
            Err(io::Error::from(self.0))
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_closed_pipe_ends_the_output_quietly_and_other_errors_are_reported() {
        let mut out = Vec::new();
        emit_to(&mut out, "seed 1\n").unwrap();
        assert_eq!(out, b"seed 1\n");
        assert!(emit_to(&mut Failing(io::ErrorKind::BrokenPipe), "x").is_ok());
        let full = emit_to(&mut Failing(io::ErrorKind::StorageFull), "x").unwrap_err();
        assert_eq!(full.kind(), io::ErrorKind::StorageFull);
    }
}

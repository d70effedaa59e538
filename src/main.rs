//! The `shimmy` command line.

use clap::Parser;
use clap::error::ErrorKind;
use shimmy::cli::Cli;
use std::io::{self, Write};
use std::process::ExitCode;

/// Standard output that remembers a closed pipe (`shimmy simulate --json | head -c1`): the
/// reader going away is not the run's failure, so the run ends quietly with exit code 0
/// instead of an error (or, from a print macro, a panic).
struct PipeAware<W> {
    inner: W,
    closed: bool,
}

impl<W: Write> PipeAware<W> {
    fn note<T>(&mut self, r: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &r
            && e.kind() == io::ErrorKind::BrokenPipe
        {
            self.closed = true;
        }
        r
    }
}

impl<W: Write> Write for PipeAware<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let r = self.inner.write(buf);
        self.note(r)
    }
    fn flush(&mut self) -> io::Result<()> {
        let r = self.inner.flush();
        self.note(r)
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            // --help and --version are answers, not errors.
            print!("{e}");
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("{}", shimmy::cli::one_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    let mut out = PipeAware {
        inner: io::stdout().lock(),
        closed: false,
    };
    let result = shimmy::commands::run(cli.command, &mut out);
    // The last buffered line reaches the pipe here; its error is only worth noting.
    let _ = out.flush();
    if out.closed {
        return ExitCode::SUCCESS;
    }
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

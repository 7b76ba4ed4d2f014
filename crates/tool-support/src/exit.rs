//! How a tool ends: one line on stderr for an error (`tool: message`, the whole context chain,
//! no backtrace) and a non-zero exit; quietly and successfully when the reader of its output
//! went away (a closed pipe is the reader's choice, as `head` makes it).

use std::fmt::Display;
use std::io;
use std::process::ExitCode;

/// The exit of a tool's `main` from the result of its work.
pub fn finish<E>(tool: &str, result: Result<(), E>) -> ExitCode
where
    E: Display + Into<Box<dyn std::error::Error + Send + Sync + 'static>>,
{
    let Err(e) = result else {
        return ExitCode::SUCCESS;
    };
    // `{:#}` prints an anyhow error's whole context chain.
    let message = one_line(&format!("{e:#}"));
    let e: Box<dyn std::error::Error + Send + Sync> = e.into();
    if is_broken_pipe(e.as_ref()) {
        return ExitCode::SUCCESS;
    }
    eprintln!("{tool}: {message}");
    ExitCode::FAILURE
}

/// A warning line: `tool: warning: message`.
pub fn warn(tool: &str, message: impl Display) {
    eprintln!("{tool}: warning: {}", one_line(&message.to_string()));
}

fn one_line(s: &str) -> String {
    s.split('\n')
        .map(str::trim_end)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Whether an error chain holds an `io::Error` of kind BrokenPipe (the reader went away).
pub fn is_broken_pipe(err: &(dyn std::error::Error + 'static)) -> bool {
    let mut e: Option<&(dyn std::error::Error + 'static)> = Some(err);
    while let Some(cur) = e {
        let io = match cur.downcast_ref::<photon_map::MapError>() {
            // The map library keeps its io::Error as a field, not as the error's source.
            Some(photon_map::MapError::Io { error, .. }) => Some(error),
            _ => cur.downcast_ref::<io::Error>(),
        };
        if io.is_some_and(|io| io.kind() == io::ErrorKind::BrokenPipe) {
            return true;
        }
        e = cur.source();
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug)]
    struct Wrap(io::Error);
    impl std::fmt::Display for Wrap {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "wrapped")
        }
    }
    impl std::error::Error for Wrap {
        fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
            Some(&self.0)
        }
    }

    #[test]
    fn broken_pipe_is_found_through_wrappers() {
        assert!(is_broken_pipe(&Wrap(io::Error::from(
            io::ErrorKind::BrokenPipe
        ))));
        assert!(!is_broken_pipe(&Wrap(io::Error::from(
            io::ErrorKind::NotFound
        ))));
        let e = photon_map::MapError::Io {
            what: "writing photon stream".into(),
            error: io::Error::from(io::ErrorKind::BrokenPipe),
        };
        assert!(is_broken_pipe(&e));
    }

    #[test]
    fn messages_fold_to_one_line() {
        assert_eq!(one_line("a\nb\n\nc\n"), "a; b; c");
        assert_eq!(one_line("plain"), "plain");
    }
}

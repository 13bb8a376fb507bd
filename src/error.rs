//! The errors a command ends with, each carrying its exit code. Command code returns them;
//! only `cli::main` prints them and turns them into the process's exit status.

use std::fmt;

/// Exit codes: 0 ok, 1 the study has errors, 2 usage, I/O or internal error, 130 interrupted.
pub const EXIT_OK: u8 = 0;
pub const EXIT_STUDY: u8 = 1;
pub const EXIT_IO: u8 = 2;
pub const EXIT_INTERRUPTED: u8 = 130;

#[derive(Debug)]
pub enum Error {
    /// The input has errors (exit 1). `rendered` holds the diagnostics as text (they point
    /// into sources that live no longer than the command), `message` a line of its own.
    Study { rendered: String, message: Option<String> },
    /// The file named on the command line cannot be read (exit 2); the loader's
    /// diagnostics say why.
    Unreadable { rendered: String },
    /// The command line asks for something impossible (exit 2).
    Usage(String),
    /// Reading or writing a file or folder failed (exit 2).
    Io(String),
    /// A broken invariant of rdaa itself (exit 2).
    Internal(String),
    /// Stopped by Ctrl-C with a resumable result (exit 130).
    Interrupted(String),
    /// Standard output was closed (`rdaa ... | head`): stop quietly, as any well-behaved
    /// command-line tool does (exit 0).
    StdoutClosed,
}

impl Error {
    /// A study error with only a message (no diagnostics).
    pub fn study(message: impl Into<String>) -> Error {
        Error::Study { rendered: String::new(), message: Some(message.into()) }
    }

    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Study { .. } => EXIT_STUDY,
            Error::Unreadable { .. } | Error::Usage(_) | Error::Io(_) | Error::Internal(_) => EXIT_IO,
            Error::Interrupted(_) => EXIT_INTERRUPTED,
            Error::StdoutClosed => EXIT_OK,
        }
    }

    /// What goes to standard error: the diagnostics, then an `error:` line (none for a
    /// closed standard output, which is not a failure).
    pub fn report(&self) -> String {
        match self {
            Error::Study { rendered, message } => {
                let mut s = rendered.clone();
                if let Some(m) = message {
                    s.push_str(&format!("error: {m}\n"));
                }
                s
            }
            Error::Unreadable { rendered } => rendered.clone(),
            Error::Usage(m) | Error::Io(m) => format!("error: {m}\n"),
            Error::Internal(m) => format!("error: internal error: {m}\n"),
            Error::Interrupted(m) => format!("{m}\n"),
            Error::StdoutClosed => String::new(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.report().trim_end())
    }
}

impl std::error::Error for Error {}

/// `n` followed by the singular or plural noun: "1 mission", "2 missions".
pub fn count(n: u64, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_reports() {
        assert_eq!(Error::study("x").exit_code(), 1);
        assert_eq!(Error::Usage("u".into()).exit_code(), 2);
        assert_eq!(Error::Io("i".into()).exit_code(), 2);
        assert_eq!(Error::Internal("b".into()).exit_code(), 2);
        assert_eq!(Error::Interrupted("stopped".into()).exit_code(), 130);
        assert_eq!(Error::StdoutClosed.exit_code(), 0);
        assert_eq!(Error::StdoutClosed.report(), "");
        let e = Error::Study { rendered: "error[E0301]: ...\n".into(), message: Some("no study".into()) };
        assert_eq!(e.report(), "error[E0301]: ...\nerror: no study\n");
        assert_eq!(Error::Internal("b".into()).report(), "error: internal error: b\n");
    }

    #[test]
    fn plural_agreement() {
        assert_eq!(count(1, "mission", "missions"), "1 mission");
        assert_eq!(count(0, "mission", "missions"), "0 missions");
        assert_eq!(count(2, "geometry", "geometries"), "2 geometries");
    }
}

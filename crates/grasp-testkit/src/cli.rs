//! Running a built binary, e.g. the `grasp` CLI from grasp-cli's integration tests.

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Command, Output};

/// A command line to run, built like [`Command`] but by value, with the arguments kept for
/// failure messages.
///
/// The binary's path is an argument because `env!("CARGO_BIN_EXE_grasp")` exists only in
/// the binary's own package: `Cli::new(env!("CARGO_BIN_EXE_grasp")).args(["faces",
/// "box.obj"]).run()`.
#[derive(Debug)]
pub struct Cli {
    command: Command,
    shown: Vec<String>,
}

impl Cli {
    /// The program to run, with no arguments yet.
    pub fn new(program: impl AsRef<OsStr>) -> Self {
        Self {
            command: Command::new(program),
            shown: Vec::new(),
        }
    }

    /// Appends one argument.
    pub fn arg(mut self, arg: impl AsRef<OsStr>) -> Self {
        self.shown.push(arg.as_ref().to_string_lossy().into_owned());
        self.command.arg(arg);
        self
    }

    /// Appends arguments.
    pub fn args<I, S>(self, args: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        args.into_iter().fold(self, Self::arg)
    }

    /// Sets an environment variable of the child.
    pub fn env(mut self, key: impl AsRef<OsStr>, value: impl AsRef<OsStr>) -> Self {
        self.command.env(key, value);
        self
    }

    /// Removes an environment variable from the child's environment.
    pub fn env_remove(mut self, key: impl AsRef<OsStr>) -> Self {
        self.command.env_remove(key);
        self
    }

    /// The child's working directory.
    pub fn current_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.command.current_dir(dir);
        self
    }

    /// The arguments, for messages.
    pub fn shown_args(&self) -> &[String] {
        &self.shown
    }

    /// The underlying command (to spawn it with piped output, say).
    pub fn into_command(self) -> Command {
        self.command
    }

    /// Runs to completion and returns the exit status and the captured output.
    pub fn run(mut self) -> Output {
        self.command
            .output()
            .unwrap_or_else(|e| panic!("running {:?} {:?}: {e}", self.command, self.shown))
    }

    /// Runs to completion and asserts exit code 0, naming the arguments and the standard
    /// error otherwise.
    pub fn run_ok(self) -> Output {
        let shown = self.shown.clone();
        let out = self.run();
        assert!(
            out.status.success(),
            "{shown:?} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        out
    }
}

/// The captured output of a run as text.
pub trait OutputText {
    /// Standard output (panics when it is not UTF-8).
    fn stdout_text(&self) -> String;
    /// Standard error (panics when it is not UTF-8).
    fn stderr_text(&self) -> String;
    /// The exit code; `None` when the child was killed by a signal.
    fn exit_code(&self) -> Option<i32>;
}

impl OutputText for Output {
    fn stdout_text(&self) -> String {
        String::from_utf8(self.stdout.clone()).expect("standard output is UTF-8")
    }

    fn stderr_text(&self) -> String {
        String::from_utf8(self.stderr.clone()).expect("standard error is UTF-8")
    }

    fn exit_code(&self) -> Option<i32> {
        self.status.code()
    }
}

//! Printing that outlives its reader: `conetrace compare … | head -1` closes standard output
//! after one line, and `println!` then panics, stopping the run before it writes its files.
//! [`say!`](crate::say) and [`tell!`](crate::tell) print a line to standard output and standard
//! error; text that can no longer be read is dropped and the work goes on.

use std::fmt::Arguments;
use std::io::{ErrorKind, Write};
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once a write to standard output failed other than by a closed pipe, so that the
/// reason is told once.
static TOLD: AtomicBool = AtomicBool::new(false);

/// Writes `text` to standard output (`to_stderr` false) or standard error.
pub fn print(to_stderr: bool, text: Arguments<'_>) {
    let result = if to_stderr {
        std::io::stderr().lock().write_fmt(text)
    } else {
        std::io::stdout().lock().write_fmt(text)
    };
    if let Err(e) = result {
        // A closed pipe is a reader that has what it wanted; anything else (a full disk
        // under a redirection) is said once on standard error, if that still works.
        if e.kind() != ErrorKind::BrokenPipe && !to_stderr && !TOLD.swap(true, Ordering::Relaxed) {
            let _ = writeln!(std::io::stderr(), "warning: standard output: {e}");
        }
    }
}

/// `println!` to standard output that neither panics nor stops the run when the reader is gone.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::terminal::print(false, format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `eprintln!` to standard error that neither panics nor stops the run when the reader is gone.
#[macro_export]
macro_rules! tell {
    ($($arg:tt)*) => {
        $crate::terminal::print(true, format_args!("{}\n", format_args!($($arg)*)))
    };
}

//! The log output of every service binary: `tracing` events on stderr, one line each, in the
//! shape the other lines of a process have (`sg-hfvc-executor: WARN rejected action 12: …`), so
//! `sg launch` prefixes them like any other line (`[executor] …`).
//!
//! Library code logs with `tracing::{info, warn, error}` and never prints; only a binary's
//! `main` installs the subscriber ([`init`]). Without a subscriber (unit tests) events go
//! nowhere. The 500 Hz paths log transitions only, never per tick.

use std::fmt;

use tracing::{Event, Subscriber};
use tracing_subscriber::fmt::format::Writer;
use tracing_subscriber::fmt::{FmtContext, FormatEvent, FormatFields};
use tracing_subscriber::registry::LookupSpan;

/// `NAME: LEVEL message key=value…`.
struct ProcessLine {
    name: &'static str,
}

impl<S, N> FormatEvent<S, N> for ProcessLine
where
    S: Subscriber + for<'a> LookupSpan<'a>,
    N: for<'a> FormatFields<'a> + 'static,
{
    fn format_event(
        &self,
        ctx: &FmtContext<'_, S, N>,
        mut writer: Writer<'_>,
        event: &Event<'_>,
    ) -> fmt::Result {
        write!(writer, "{}: {} ", self.name, event.metadata().level())?;
        ctx.field_format().format_fields(writer.by_ref(), event)?;
        writeln!(writer)
    }
}

/// Installs the stderr subscriber of binary `name` (INFO and above). A second call, or a
/// subscriber installed before, leaves the first one in place.
pub fn init(name: &'static str) {
    let subscriber = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_max_level(tracing::Level::INFO)
        // Its own error report is an `eprintln!`, which panics on a closed stderr (the pipe of
        // a supervisor that died): a process that loses its log must still shut down. (Set
        // before the event format, which keeps it.)
        .log_internal_errors(false)
        .event_format(ProcessLine { name })
        .finish();
    // Already installed: keep it.
    let _ = tracing::subscriber::set_global_default(subscriber);
}

/// Writes one line to stderr, ignoring a closed or broken stderr. `eprintln!` panics when the
/// write fails — as it does once the supervisor that reads a child's stderr has died — and a
/// process that loses its log must still run its shutdown (hold, stop the arm).
pub fn line(text: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// `eprintln!` without the panic: [`line()`] with `format!` arguments.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::logging::line(format_args!($($arg)*))
    };
}

#[cfg(test)]
mod tests {
    #[test]
    fn say_formats_like_eprintln() {
        // Nothing to assert on stderr here; this checks the macro expands and never panics.
        crate::say!("sg-test: {} {:.1}", "ready", 1.25);
    }
}

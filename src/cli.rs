//! The command line, as a function from arguments to output so it is tested in-process.

use std::io::Write;

/// What went wrong on the command line.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Unknown command or bad arguments.
    #[error("{0}\n\n{USAGE}")]
    Usage(String),
    /// Writing the output failed.
    #[error("cannot write output: {0}")]
    Io(#[from] std::io::Error),
}

const USAGE: &str = "usage: spaceframe <command> [args]\n\
commands:\n  \
  demo [RINGS [RISE]]  the studio's test surface (default 10 rings, 8 m): counts and checksum as JSON\n  \
  version         print the version";

/// Runs one command line (without the program name), writing results to `out`.
pub fn run(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    match args.first().map(String::as_str) {
        Some("version") => writeln!(out, "spaceframe {}", env!("CARGO_PKG_VERSION"))?,
        Some("demo") => {
            let rings = match args.get(1) {
                None => 10,
                Some(s) => s.parse().map_err(|_| CliError::Usage(format!("RINGS must be a whole number, not {s:?}")))?,
            };
            let rise = match args.get(2) {
                None => 8.0,
                Some(s) => s.parse().map_err(|_| CliError::Usage(format!("RISE must be a number of metres, not {s:?}")))?,
            };
            let s = crate::demo::test_surface(rings, rise).map_err(|e| CliError::Usage(e.to_string()))?;
            let flat = crate::buffers::FlatModel::from_surface(&s);
            let summary = serde_json::json!({
                "nodes": s.mesh.vertex_count(),
                "bars": s.mesh.edge_count(),
                "faces": s.mesh.face_count(),
                "checksum": format!("{:016x}", flat.checksum),
            });
            writeln!(out, "{summary:#}")?;
        }
        Some("help") | Some("--help") | Some("-h") => writeln!(out, "{USAGE}")?,
        Some(other) => return Err(CliError::Usage(format!("unknown command {other:?}"))),
        None => return Err(CliError::Usage("no command given".into())),
    }
    Ok(())
}

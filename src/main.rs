//! The `spaceframe` command line.

use std::process::ExitCode;

fn main() -> ExitCode {
    keep_freed_memory();
    let args: Vec<String> = std::env::args().skip(1).collect();
    match spaceframe::cli::run(&args, &mut std::io::stdout()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("spaceframe: {e}");
            // A finished run with warnings under --strict is 1; an error is 2.
            ExitCode::from(if matches!(e, spaceframe::cli::CliError::Strict(_)) { 1 } else { 2 })
        }
    }
}

/// Keeps the memory the pipeline frees for its next allocations. glibc's malloc gives the
/// top of its heap back to the system once 128 KiB are free there, and serves large blocks
/// from fresh mappings unmapped on free; the steps free and allocate buffers of tens of MB
/// one after another, so each step faulted its pages in again (a cold full-level run:
/// 89,000 page faults for a 220 MB peak, about 57,000 with these settings). Blocks up to
/// 32 MiB (glibc's largest threshold) now come from the heap, which is trimmed only when
/// 1 GiB lies free at its top. The library allocates the same either way.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_freed_memory() {
    // SAFETY: mallopt only sets malloc's parameters, before anything else runs or allocates
    // a thread; an unaccepted value leaves the parameter as it was.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
}

/// Other platforms' allocators keep their defaults.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_freed_memory() {}

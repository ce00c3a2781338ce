//! `--quiet` for what the GPU drivers print: the Vulkan loader and Mesa write to the process's
//! stderr while adapters are enumerated (e.g. "XDG_RUNTIME_DIR is invalid or not set" on a
//! headless machine); with `-q` that descriptor points at /dev/null for the duration.

/// Runs `f` with file descriptor 2 sent to /dev/null when `quiet`, restoring it afterwards.
pub fn without_driver_messages<T>(quiet: bool, f: impl FnOnce() -> T) -> T {
    if !quiet {
        return f();
    }
    // SAFETY: dup/open/dup2/close on descriptors this function owns; fd 2 is restored before
    // returning, and nothing else in the process changes it meanwhile.
    let saved = unsafe { libc::dup(2) };
    let null = unsafe { libc::open(c"/dev/null".as_ptr(), libc::O_WRONLY) };
    if saved < 0 || null < 0 {
        unsafe {
            if saved >= 0 {
                libc::close(saved);
            }
            if null >= 0 {
                libc::close(null);
            }
        }
        return f();
    }
    unsafe {
        libc::dup2(null, 2);
        libc::close(null);
    }
    let out = f();
    unsafe {
        libc::dup2(saved, 2);
        libc::close(saved);
    }
    out
}

/// `-q`, set once from the command line before a command runs.
static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Sets `-q` for the rest of the process.
pub fn set(quiet: bool) {
    QUIET.store(quiet, std::sync::atomic::Ordering::Relaxed);
}

/// Whether `-q` was given: commands then print nothing but warnings, errors and what `--json`
/// asks for.
pub fn on() -> bool {
    QUIET.load(std::sync::atomic::Ordering::Relaxed)
}

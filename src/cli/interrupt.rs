//! Ctrl-C and termination signals during a render. The first SIGINT asks
//! the render to stop after the pass in progress (it then writes the image
//! of the passes done); a second SIGINT, or SIGTERM or SIGHUP, exits at
//! once, removing the temporary files of outputs not yet committed, so no
//! partial file is left behind.

use std::ffi::CString;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU32, Ordering};

static INTERRUPTS: AtomicU32 = AtomicU32::new(0);
/// Whether a first SIGINT only asks the work to stop (a render's passes).
static GRACEFUL: AtomicBool = AtomicBool::new(false);

/// The temporaries the handler removes: C strings leaked on purpose, since
/// a signal handler may read them at any time.
const SLOTS: usize = 8;
static TEMPORARIES: [AtomicPtr<libc::c_char>; SLOTS] =
    [const { AtomicPtr::new(std::ptr::null_mut()) }; SLOTS];

extern "C" fn on_signal(signal: libc::c_int) {
    let count = INTERRUPTS.fetch_add(1, Ordering::SeqCst) + 1;
    if signal == libc::SIGINT && count == 1 && GRACEFUL.load(Ordering::SeqCst) {
        return;
    }
    // Only async-signal-safe calls from here on.
    for slot in &TEMPORARIES {
        let path = slot.load(Ordering::SeqCst);
        if !path.is_null() {
            // SAFETY: a slot holds null or a CString leaked by remove_on_exit.
            unsafe { libc::unlink(path) };
        }
    }
    let message = b"interrupted: stopped at once; the output in progress was removed\n";
    // SAFETY: the buffer is valid for its length; both calls are
    // async-signal-safe.
    unsafe {
        libc::write(2, message.as_ptr().cast(), message.len());
        libc::_exit(128 + signal);
    }
}

/// Installs the handler for SIGINT, SIGTERM and SIGHUP; with `graceful`,
/// a first SIGINT only sets `requested`.
pub fn install(graceful: bool) {
    GRACEFUL.store(graceful, Ordering::SeqCst);
    // Every output's temporary is registered before it is created.
    caustics::output::watch_temporaries(caustics::output::TemporaryWatch {
        created: remove_on_exit,
        gone: forget,
    });
    for signal in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: a zeroed sigaction is valid, and the handler only makes
        // async-signal-safe calls.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}

/// Whether a first Ctrl-C asked the render to stop.
pub fn requested() -> bool {
    INTERRUPTS.load(Ordering::SeqCst) > 0
}

/// Has the handler remove `path` if the process is stopped at once. The
/// same path registered again takes no second slot.
pub fn remove_on_exit(path: &Path) {
    let Ok(c_path) = CString::new(path.as_os_str().as_encoded_bytes()) else {
        return;
    };
    for slot in &TEMPORARIES {
        let current = slot.load(Ordering::SeqCst);
        // SAFETY: a non-null slot holds a CString leaked by this function.
        if !current.is_null() && unsafe { std::ffi::CStr::from_ptr(current) } == c_path.as_c_str() {
            return;
        }
    }
    let raw = c_path.into_raw();
    for slot in &TEMPORARIES {
        if slot
            .compare_exchange(
                std::ptr::null_mut(),
                raw,
                Ordering::SeqCst,
                Ordering::SeqCst,
            )
            .is_ok()
        {
            return;
        }
    }
    // All slots taken: free it again (the outputs of one command are few).
    // SAFETY: `raw` came from into_raw above and no slot holds it.
    drop(unsafe { CString::from_raw(raw) });
}

/// The handler no longer removes `path` (it was renamed into place).
pub fn forget(path: &Path) {
    let Ok(c_path) = CString::new(path.as_os_str().as_encoded_bytes()) else {
        return;
    };
    for slot in &TEMPORARIES {
        let current = slot.load(Ordering::SeqCst);
        // SAFETY: a non-null slot holds a CString leaked by remove_on_exit.
        if !current.is_null()
            && unsafe { std::ffi::CStr::from_ptr(current) } == c_path.as_c_str()
            && slot
                .compare_exchange(
                    current,
                    std::ptr::null_mut(),
                    Ordering::SeqCst,
                    Ordering::SeqCst,
                )
                .is_ok()
        {
            // Left allocated: the handler may be reading it right now.
            return;
        }
    }
}

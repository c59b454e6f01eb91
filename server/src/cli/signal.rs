//! Ctrl-C and SIGTERM: `serve` shuts down on the first; `train` stops after its current
//! update with a checkpoint on the first and quits at once on the second.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Exit status of a run quit by a second interrupt (128 + SIGINT).
const QUIT_STATUS: i32 = 130;

/// Completes on the next Ctrl-C (SIGINT) or, on Unix, SIGTERM.
pub async fn interrupted() {
    let ctrl_c = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut term =
            match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(t) => t,
                Err(_) => {
                    let _ = ctrl_c.await;
                    return;
                }
            };
        tokio::select! {
            _ = ctrl_c => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = ctrl_c.await;
    }
}

/// A flag raised by the first interrupt ([`interrupted`]), watched on a thread of its own,
/// which then logs `what_next` for the user; the second interrupt ends the process with
/// status 130.
pub fn stop_flag(what_next: &'static str) -> std::io::Result<Arc<AtomicBool>> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let flag = Arc::new(AtomicBool::new(false));
    let raised = flag.clone();
    std::thread::Builder::new()
        .name("interrupts".into())
        .spawn(move || {
            runtime.block_on(async {
                interrupted().await;
                raised.store(true, Ordering::SeqCst);
                tracing::info!("interrupted: {what_next} (again to quit at once)");
                interrupted().await;
                std::process::exit(QUIT_STATUS);
            })
        })?;
    Ok(flag)
}

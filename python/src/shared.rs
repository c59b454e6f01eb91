//! [`Shared`]: a Rust value that Python objects hold and use with the GIL released. Its lock
//! is taken only inside `Python::detach`, so no thread ever waits for it while holding the
//! GIL (which the thread holding the lock may need back).

use std::sync::{Mutex, MutexGuard};

use pyo3::prelude::*;

use crate::error::Fallible;

/// A value used from Python with the GIL released.
pub struct Shared<T> {
    inner: Mutex<T>,
}

impl<T: Send> Shared<T> {
    /// Wraps `value`.
    pub fn new(value: T) -> Self {
        Self {
            inner: Mutex::new(value),
        }
    }

    fn lock(&self) -> MutexGuard<'_, T> {
        // A panic is caught inside the lock (`error::guarded`), so poisoning only marks a
        // value whose user already reported the error.
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// `f` on the value with the GIL released; its error as a Python exception.
    pub fn run<R: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut T) -> Fallible<R> + Send,
    ) -> PyResult<R> {
        Ok(py.detach(|| f(&mut self.lock()))?)
    }
}

//! What the benches share.

use criterion::Criterion;
use std::time::Duration;

/// Two cores and big inputs: few samples, short windows.
pub fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
}

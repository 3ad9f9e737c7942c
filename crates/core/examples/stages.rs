//! Time each stage of the whole path on one file:
//! `cargo run --release -p quarry-core --example stages -- FILE [THREADS]`
//! (`NO_TORQUE=1` leaves the Torque package out; `OVERLAP=deform` etc. sets the overlap
//! handler, which the scan needs).

use quarry_core::pipeline::{ConvertOptions, Input, convert};
use quarry_core::{Progress, Stage, StageTimes};
use std::time::Instant;

struct Timer {
    start: Instant,
    times: StageTimes,
}

impl Progress for Timer {
    fn report(&mut self, stage: Stage, fraction: f64) {
        self.times.record(stage, fraction, self.start.elapsed().as_secs_f64());
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: stages FILE [THREADS]")?;
    let threads: usize = args.next().map(|t| t.parse()).transpose()?.unwrap_or(0);
    let mut opts = ConvertOptions::default();
    opts.torque = std::env::var_os("NO_TORQUE").is_none();
    if let Ok(h) = std::env::var("OVERLAP") {
        opts.overlap = Some(h.parse()?);
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let bytes = std::fs::read(&path)?;
    let input = Input::new(path.clone(), bytes);
    let mut timer = Timer { start: Instant::now(), times: StageTimes::default() };
    let out = pool.install(|| convert(&[input], &opts, &mut timer))?;
    let total = timer.start.elapsed().as_secs_f64();
    for (s, t) in &timer.times.times(total) {
        println!("{:<12} {:>8.3} s", s.name(), t);
    }
    println!("{:<12} {:>8.3} s  ({} threads)", "total", total, pool.current_num_threads());
    let s = &out.stats;
    println!(
        "points {} (-{} repeated), faces {}, brushes {} ({} prisms, {} converged), map {} bytes, torque pieces {}",
        s.points,
        s.duplicates_removed,
        s.faces,
        s.brushes,
        s.prisms,
        s.converged,
        out.map.len(),
        s.torque_pieces
    );
    println!("leak search: {:?} cells/flooded, leaked {}, openings {}", s.leak_cells, s.leaked, s.openings);
    for w in &out.warnings {
        println!("warning: {w}");
    }
    Ok(())
}

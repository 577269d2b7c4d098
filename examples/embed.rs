//! The engine as a library: Fig. 3 of the paper (the RM-DTC loop for the double integrator
//! with dead time) from strings held in memory, run twice through one `Simulation`.
//!
//! `cargo run --release --example embed` prints the diagram's name, then, as its last line,
//! `max |run1 - run2| = 0` (every recorded value of the two runs is compared bit for bit) and
//! y(10). The diagram and its five subsystem files are compiled into the program
//! (`include_str!`) and served by a `MemorySource`: nothing is read from disk at run time.
//! tests/embed_example.rs checks the last line, y(10) against the closed form of Fig. 3's
//! setpoint response (docs/paper.md, N2).

use blocksim_engine::{MemorySource, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let source = MemorySource::new()
        .with(
            "fig03.yaml",
            include_str!("../diagrams/fig03_rm_dtc_dipdt.yaml"),
        )
        .with(
            "lib/rm_dtc_dipdt.yaml",
            include_str!("../diagrams/lib/rm_dtc_dipdt.yaml"),
        )
        .with(
            "lib/dipdt_plant.yaml",
            include_str!("../diagrams/lib/dipdt_plant.yaml"),
        )
        .with(
            "lib/dipdt_primary_loop.yaml",
            include_str!("../diagrams/lib/dipdt_primary_loop.yaml"),
        )
        .with(
            "lib/dipdt_observer.yaml",
            include_str!("../diagrams/lib/dipdt_observer.yaml"),
        )
        .with(
            "lib/dipdt_disturbance_ff.yaml",
            include_str!("../diagrams/lib/dipdt_disturbance_ff.yaml"),
        );
    let mut sim = Simulation::from_source(source, "fig03.yaml", &blocksim::registry())?;
    println!("{}", sim.model().name());

    let first = sim.run()?.clone();
    let second = sim.run()?;
    let mut largest = 0.0f64;
    for (a, b) in first.columns.iter().zip(&second.columns) {
        for (x, y) in a.iter().zip(b) {
            largest = largest.max((x - y).abs());
        }
    }
    if first.t != second.t || first.columns.len() != second.columns.len() {
        largest = f64::INFINITY;
    }
    let y10 = second
        .at("plant.y", 10.0)
        .ok_or("plant.y is not recorded")?;
    println!("max |run1 - run2| = {largest}, y(10) = {y10:.12}");
    Ok(())
}

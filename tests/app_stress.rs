//! The stress suite (`cesta stress`) as a test: every case passes for every algorithm, and the
//! suite can fail — a 5 % energy gain is caught by the furnace.

use cesta::film::Frame;
use cesta::render::{Algorithm, AlgorithmEntry, Settings};
use cesta::scene::Scene;
use cesta::app::stress;

#[test]
fn every_stress_case_passes_for_every_algorithm() {
    let entries: Vec<&AlgorithmEntry> = cesta::chapters::ALGORITHMS.iter().collect();
    let outcomes = stress::all(&entries, 16);
    let table = stress::table(&outcomes);
    eprintln!("{table}");
    assert!(outcomes.len() > 100, "the suite shrank: {} cases", outcomes.len());
    assert!(outcomes.iter().all(|o| o.passed), "stress cases failed:\n{table}");
}

/// Path tracing that returns 5 % too much.
struct Brighter(Box<dyn Algorithm>);

impl Algorithm for Brighter {
    fn iteration(&self, scene: &Scene, settings: &Settings, iteration: u32, frame: &mut Frame) {
        self.0.iteration(scene, settings, iteration, frame);
        for p in &mut frame.pixels {
            *p *= 1.05;
        }
    }
}

#[test]
fn the_furnace_catches_a_five_percent_energy_gain() {
    let entry = AlgorithmEntry {
        name: "pt",
        chapter: "test",
        summary: "path tracing, 5 % too bright",
        options: &[],
        new: |scene, settings, options| Ok(Box::new(Brighter(cesta::chapters::find("pt").unwrap().build(scene, settings, options)?))),
    };
    let outcomes = stress::furnace_cases(&[&entry], 16);
    eprintln!("{}", stress::table(&outcomes));
    assert!(outcomes.iter().all(|o| !o.passed), "a 5 % gain must fail every furnace case");
}

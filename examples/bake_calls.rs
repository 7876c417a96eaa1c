//! The library's per-call time for an in-memory bake, the baseline of the Python module's
//! overhead (`bench/python.py`): a SIZE² float field baked N times through the path
//! `Baker.bake` takes (`job::memory_job` then `job::bake_memory`), on one baker.
//!
//! `cargo run --release --example bake_calls -- N SIZE` prints the calls' median, in ms.

use bumpbake::job::{bake_memory, memory_job, Chain, MapName, Origin};
use bumpbake::{Baker, BakerOptions, HeightField, SampleDepth};
use std::collections::BTreeMap;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).ok_or("usage: bake_calls N SIZE")?.parse()?;
    let size: u32 = args.get(2).ok_or("usage: bake_calls N SIZE")?.parse()?;
    let mut baker = Baker::new(&BakerOptions::default())?;
    let field = HeightField::from_fn(size, size, SampleDepth::F32, |c, r| 0.5 + 0.25 * ((c as f32 / 8.0).sin() * (r as f32 / 8.0).cos()));
    let table = BTreeMap::from([("strength".to_string(), toml::Value::Float(4.0))]);
    let mut times = Vec::new();
    // As the Python benchmark does: five calls first, then `n` timed.
    for k in 0..n + 5 {
        let t = Instant::now();
        let (job, plan) = memory_job(&table, &[], &[MapName::Normals], Chain::None, &Origin::Keywords)?;
        let maps = bake_memory(&mut baker, &job, &plan, field.clone())?;
        std::hint::black_box(maps.normals);
        if k >= 5 {
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    times.sort_by(f64::total_cmp);
    println!("{:.4}", times[times.len() / 2]);
    Ok(())
}

//! `prefilter scenes`: the built-in scenes, one line each, and the size parameters some take
//! (`NAME:N`).

use prefilter::scene::patterns;

pub fn run() -> Result<(), Box<dyn std::error::Error>> {
    let width = patterns::all()
        .iter()
        .map(|p| p.name.len())
        .max()
        .unwrap_or(0);
    for p in patterns::all() {
        let (w, h) = p.default_size;
        println!("{:width$}  {w:>4}x{h:<4}  {}", p.name, p.summary);
    }
    let sized: Vec<_> = patterns::all()
        .iter()
        .filter_map(|p| patterns::size_parameter(p.name))
        .collect();
    if !sized.is_empty() {
        println!("\nNAME:N sets a scene's size parameter (e.g. deep-overlap:1000):");
        for s in sized {
            println!(
                "  {}:N  N = {}, {} to {}",
                s.scene,
                s.what,
                s.range.start(),
                s.range.end()
            );
        }
    }
    Ok(())
}

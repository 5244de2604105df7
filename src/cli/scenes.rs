//! `prefilter scenes`: the built-in scenes, one line each.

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
    Ok(())
}

//! Fuzz target `gltf_load`: arbitrary bytes into the glTF loader's in-memory entry point,
//! `prefilter::scene::gltf::load_slice`, as a `.glb` or a `.gltf` (the loader tells them apart
//! by the magic). The loader promises a typed error, never a panic, for every input (DESIGN
//! §10); libFuzzer reports any panic, overflow or sanitizer finding as a crash.
//!
//! The memory bound is lowered to 256 MiB so that an input the loader legitimately accepts
//! (a small file whose sparse accessors claim many vertices) stays under libFuzzer's default
//! 2 GiB RSS limit; a refusal above the bound is a normal `TooLarge` error.

#![no_main]

use libfuzzer_sys::fuzz_target;
use prefilter::scene::gltf::{LoadOptions, load_slice};

const MAX_BYTES: u64 = 256 << 20;

fuzz_target!(|data: &[u8]| {
    let options = LoadOptions::DEFAULT.with_max_bytes(MAX_BYTES);
    // External buffer URIs have no base directory here, so they are refused, not read.
    if let Err(e) = load_slice(data, None, "fuzz.glb", &options) {
        // Formatting the message is part of the contract too (every message names the file).
        assert!(e.to_string().starts_with("fuzz.glb: "));
    }
});

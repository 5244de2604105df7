//! Built-in scenes (DESIGN §8).

//! Errors against a reference, in linear light (DESIGN §9).

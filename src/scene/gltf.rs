//! glTF 2.0 loader (issue 6).

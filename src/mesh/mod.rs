//! Triangle meshes: import from OBJ, glTF 2.0 and PLY, and procedural
//! generators for tests and benchmarks.

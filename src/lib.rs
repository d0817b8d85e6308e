//! Root package of the armsim workspace. It holds no code: it exists so that the end-to-end tests
//! under `tests/` are compiled against the workspace's crates.

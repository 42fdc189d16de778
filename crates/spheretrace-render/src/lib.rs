//! Sphere-tracing renderer (in progress).

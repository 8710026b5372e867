//! Python bindings (feature "python").

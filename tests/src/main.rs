//! lfd integration tests: one binary, one module per topic.

//! `export` on real logs: the Foxglove view, CSV and JSONL, and the official Python readers.

//! `export`: views of a log for other tools (Foxglove MCAP, CSV per channel, JSONL). It reads a log and writes new files; it never changes the log.

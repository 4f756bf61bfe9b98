//! Bad input through the binaries: every case of the README's bad-input table gets its error and exit code 2.

//! Bad input at the library level: every case of the README's bad-input table (scenario, demo CSV, log) gets a clear error naming the file and the place.

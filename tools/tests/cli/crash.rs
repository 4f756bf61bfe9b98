//! Crash and resume: `simulate` killed with SIGKILL at seeded points, the log it leaves, and `simulate --resume`.

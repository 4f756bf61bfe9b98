//! `analyze`: the attempt table, per-vegetable summary, plots and the HTML report, all from a log alone (a truncated one too). It reads logs and never writes them.

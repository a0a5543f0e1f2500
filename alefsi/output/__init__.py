"""What a run leaves behind, the same for every method: reduced results, summary.json (provenance,
SI units, RMSEs), the run folder and its files, progress lines."""

# Benchmarks (owned by the performance work). Empty for now.

"""Library code for running the node's pipeline offline: over bags, and scaled workloads for benchmarks."""

"""tacframe-flaky: latency, dropouts and stalls on top of any tactile driver."""

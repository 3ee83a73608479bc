"""The online energy monitor: samples in, state and predictions out (O(1) per sample)."""

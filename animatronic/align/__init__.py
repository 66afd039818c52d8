"""Phone timings from audio, or from word-level timings: the `align` stage (after timings and tts)."""

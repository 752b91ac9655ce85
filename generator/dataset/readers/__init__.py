"""Readers (and writers) of other data set layouts: SynthHands, EgoDexter."""

# datasets/: Robomimic-format HDF5 readers and writers, data generation, sampling.

"""Other projects' dataset formats, both ways (our HDF5 layout is ``glovla.datafile``)."""

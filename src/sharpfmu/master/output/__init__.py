"""What the master writes: result tables (CSV/HDF5), plots, ParaView series (the SSP file: sharpfmu.master.cosim.ssp)."""

# model_import: the authors' Keras HDF5 weights -> a PFADN model.
polar_layer_library(model_import SOURCES keras_import.cpp LIBS hdf5::hdf5)

/* placeholder: the Plot3D reader is being written here */

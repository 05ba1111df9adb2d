# Finds Debian's liblbfgsb (the reference Fortran L-BFGS-B 3.0, package liblbfgsb-dev).
# The package ships no header and no CMake config; lobe/optim/Lbfgsb.h declares setulb_.
# Defines the imported target LBFGSB::LBFGSB.
find_library(LBFGSB_LIBRARY NAMES lbfgsb)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(LBFGSB REQUIRED_VARS LBFGSB_LIBRARY)
if(LBFGSB_FOUND AND NOT TARGET LBFGSB::LBFGSB)
  add_library(LBFGSB::LBFGSB UNKNOWN IMPORTED)
  set_target_properties(LBFGSB::LBFGSB PROPERTIES IMPORTED_LOCATION "${LBFGSB_LIBRARY}")
endif()
mark_as_advanced(LBFGSB_LIBRARY)

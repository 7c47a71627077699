# FindSiconosKernel: the Siconos C++ kernel (Debian's libsiconos-kernel-dev), for benchmarks/peers only.
#
# Why a find module and not find_package(siconos CONFIG): Debian's siconos-config.cmake (shipped by
# libsiconos-numerics-dev, labelled 4.5.0 although the package is 4.4.0+dfsg-2) stops the configure with a
# FATAL_ERROR unless /usr/bin/siconos and the control/mechanics/io libraries of the full siconos package are
# installed, and a FATAL_ERROR cannot be caught. This module looks only for what the kernel API needs.
#
# Result: SiconosKernel_FOUND and the imported target SiconosKernel::kernel (headers as SYSTEM includes, so
# the Siconos headers' own warnings do not show in our -Wall -Wextra -Wpedantic build).
# Disable with -DCMAKE_DISABLE_FIND_PACKAGE_SiconosKernel=ON.

find_path(SiconosKernel_INCLUDE_DIR NAMES SiconosKernel.hpp PATH_SUFFIXES siconos/kernel)
find_path(SiconosKernel_CONFIG_INCLUDE_DIR NAMES SiconosConfig.h PATH_SUFFIXES siconos)
find_path(SiconosKernel_NUMERICS_INCLUDE_DIR NAMES SiconosNumerics.h PATH_SUFFIXES siconos/numerics)
# CSparseMatrix.h (numerics) includes SuiteSparse's cs.h.
find_path(SiconosKernel_CSPARSE_INCLUDE_DIR NAMES cs.h PATH_SUFFIXES suitesparse)
find_library(SiconosKernel_LIBRARY NAMES siconos_kernel)
find_library(SiconosKernel_NUMERICS_LIBRARY NAMES siconos_numerics)
find_library(SiconosKernel_EXTERNALS_LIBRARY NAMES siconos_externals)

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(SiconosKernel
  REQUIRED_VARS SiconosKernel_LIBRARY SiconosKernel_NUMERICS_LIBRARY SiconosKernel_EXTERNALS_LIBRARY
                SiconosKernel_INCLUDE_DIR SiconosKernel_CONFIG_INCLUDE_DIR
                SiconosKernel_NUMERICS_INCLUDE_DIR SiconosKernel_CSPARSE_INCLUDE_DIR)
mark_as_advanced(SiconosKernel_INCLUDE_DIR SiconosKernel_CONFIG_INCLUDE_DIR SiconosKernel_NUMERICS_INCLUDE_DIR
                 SiconosKernel_CSPARSE_INCLUDE_DIR SiconosKernel_LIBRARY SiconosKernel_NUMERICS_LIBRARY
                 SiconosKernel_EXTERNALS_LIBRARY)

if(SiconosKernel_FOUND AND NOT TARGET SiconosKernel::kernel)
  add_library(SiconosKernel::kernel INTERFACE IMPORTED)
  # Include directories of an IMPORTED target are SYSTEM includes.
  set_target_properties(SiconosKernel::kernel PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES
      "${SiconosKernel_INCLUDE_DIR};${SiconosKernel_CONFIG_INCLUDE_DIR};${SiconosKernel_NUMERICS_INCLUDE_DIR};${SiconosKernel_CSPARSE_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES
      "${SiconosKernel_LIBRARY};${SiconosKernel_NUMERICS_LIBRARY};${SiconosKernel_EXTERNALS_LIBRARY}")
endif()

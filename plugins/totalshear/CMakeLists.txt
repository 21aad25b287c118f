# The granwave total-shear plugin: pair gran/hooke/total and fix wall/gran/total for the
# LAMMPS of the pinned PyPI wheel, which ships the PLUGIN package, its headers and a CMake
# package config. decks/plugin.py runs this build (cmake >= 3.16, a C++17 compiler, the
# wheel's MPICH wrapper as MPI_CXX_COMPILER) into an ignored folder.
cmake_minimum_required(VERSION 3.16)
project(granwave_totalshear LANGUAGES CXX)

# LAMMPS_DIR: the wheel's lammps/cmake/LAMMPS folder. Its LAMMPSConfig.cmake cannot be
# used with find_package(LAMMPS): it derives the install prefix four folders above itself,
# which in the wheel's layout is site-packages, not site-packages/lammps, and stops on the
# files it then cannot find. The imported library is declared here from the same folder,
# with the compile definitions the wheel's own target file states.
if(NOT LAMMPS_DIR OR NOT EXISTS "${LAMMPS_DIR}/LAMMPS_Targets.cmake")
  message(FATAL_ERROR "LAMMPS_DIR must name the wheel's lammps/cmake/LAMMPS folder")
endif()
get_filename_component(LAMMPS_WHEEL "${LAMMPS_DIR}/../.." ABSOLUTE)
file(STRINGS "${LAMMPS_DIR}/LAMMPS_Targets.cmake" _defs REGEX "INTERFACE_COMPILE_DEFINITIONS")
string(REGEX MATCHALL "LAMMPS_[A-Z]+" LAMMPS_DEFINITIONS "${_defs}")

find_package(MPI REQUIRED CXX)
add_library(lammps_wheel SHARED IMPORTED)
set_target_properties(lammps_wheel PROPERTIES
  IMPORTED_LOCATION "${LAMMPS_WHEEL}/liblammps.so.0"
  INTERFACE_INCLUDE_DIRECTORIES "${LAMMPS_WHEEL}/include/lammps"
  INTERFACE_COMPILE_DEFINITIONS "${LAMMPS_DEFINITIONS}"
  INTERFACE_LINK_LIBRARIES MPI::MPI_CXX)

add_library(totalshearplugin MODULE
  plugin.cpp pair_gran_hooke_total.cpp fix_wall_gran_total.cpp fix_contact_history.cpp)
target_link_libraries(totalshearplugin PRIVATE lammps_wheel)
target_compile_features(totalshearplugin PRIVATE cxx_std_17)
# no fused multiply-add: the styles must give gran/hooke/history's and wall/gran's numbers
# to the last bit where the laws agree
target_compile_options(totalshearplugin PRIVATE -ffp-contract=off)
set_target_properties(totalshearplugin PROPERTIES PREFIX "" SUFFIX ".so")

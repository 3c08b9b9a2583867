# Every third-party dependency, found once. toolchains/install-deps.sh installs them all.
if(QUADPIPS_SANITIZE)
  add_compile_options(-fsanitize=${QUADPIPS_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${QUADPIPS_SANITIZE})
endif()

if(QUADPIPS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "QUADPIPS_FUZZ needs clang (libFuzzer): configure with the preset fuzz")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(QUADPIPS_STATIC)
  # Prefer archives wherever the distribution ships one (OpenCV, Ipopt, yaml-cpp, libsocketcan);
  # what has only a shared object (Fast DDS, fastcdr, urdfdom, MuJoCo, glibc) stays shared.
  set(CMAKE_FIND_LIBRARY_SUFFIXES .a ${CMAKE_FIND_LIBRARY_SUFFIXES})
  add_link_options(-static-libstdc++ -static-libgcc)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn rgbd)
find_package(urdfdom REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(nlohmann_json 3 REQUIRED)  # reports and the benchmark's results (header-only)

# Ipopt and MuJoCo ship pkg-config files / plain libraries in Debian 12.
# Ipopt stays shared even under QUADPIPS_STATIC: Debian's libipopt.a and MUMPS archives need
# their whole Fortran/MPI-stub closure (mumps_common, mpiseq, gfortran, metis) on the link line.
set(_quadpips_suffixes ${CMAKE_FIND_LIBRARY_SUFFIXES})
set(CMAKE_FIND_LIBRARY_SUFFIXES .so .a)  # .a: glibc 2.36 ships libdl as an empty archive only
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
set(CMAKE_FIND_LIBRARY_SUFFIXES ${_quadpips_suffixes})
find_library(MUJOCO_LIBRARY NAMES mujoco REQUIRED)
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
if(NOT TARGET mujoco::mujoco)
  add_library(mujoco::mujoco UNKNOWN IMPORTED)
  set_target_properties(mujoco::mujoco PROPERTIES IMPORTED_LOCATION ${MUJOCO_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${MUJOCO_INCLUDE_DIR})
endif()

# yaml-cpp's Debian config names the target yaml-cpp (no namespace) in 0.7.
if(TARGET yaml-cpp::yaml-cpp)
  set(QUADPIPS_YAML yaml-cpp::yaml-cpp)
else()
  set(QUADPIPS_YAML yaml-cpp)
endif()

# cmake -DPOLAR_SOURCE_DIR=DIR -P cmake/CheckLayers.cmake
#
# Checks that no source of a layer (cmake/PolarLayers.cmake) includes a header of a layer
# that is not below it: every quoted include "X/..." must name the layer's own folder,
# a layer below it, or "polar/" (the generated wire schemas) where the layer may use
# them; an include without a folder is a header of the same folder. Prints one line per
# upward include (file:line, what it includes, what the layer may include) and fails if
# there is any; otherwise a one-line summary. The test architecture.layers runs it.
cmake_minimum_required(VERSION 3.25)
include(${CMAKE_CURRENT_LIST_DIR}/PolarLayers.cmake)
if(NOT POLAR_SOURCE_DIR)
  message(FATAL_ERROR "usage: cmake -DPOLAR_SOURCE_DIR=DIR -P CheckLayers.cmake")
endif()

# Which layer a quoted include names: the first folder of its path, as the include
# directories are set up (daemon/ for the daemon's layers, the source root for scene/).
set(header_layer_polar polar)
foreach(layer IN LISTS POLAR_LAYERS)
  get_filename_component(folder_name ${POLAR_LAYER_FOLDER_${layer}} NAME)
  set(header_layer_${folder_name} ${layer})
endforeach()

set(violations "")
set(files_read 0)
set(includes_read 0)
foreach(layer IN LISTS POLAR_LAYERS)
  set(folder ${POLAR_SOURCE_DIR}/${POLAR_LAYER_FOLDER_${layer}})
  polar_layer_allowed_includes(${layer} allowed)
  file(GLOB_RECURSE sources LIST_DIRECTORIES false ${folder}/*.h ${folder}/*.cpp ${folder}/*.inc ${folder}/*.h.in)
  # A layer folder inside another (none today) would be checked as its own layer.
  foreach(file IN LISTS sources)
    math(EXPR files_read "${files_read} + 1")
    file(STRINGS ${file} lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
    file(STRINGS ${file} all_lines)
    foreach(line IN LISTS lines)
      math(EXPR includes_read "${includes_read} + 1")
      string(REGEX MATCH "\"([^\"]+)\"" _ "${line}")
      set(path ${CMAKE_MATCH_1})
      if(NOT path MATCHES "/")
        continue() # same folder
      endif()
      string(REGEX MATCH "^[^/]+" first "${path}")
      if(DEFINED header_layer_${first})
        set(target_layer ${header_layer_${first}})
      else()
        set(target_layer "")
      endif()
      if(target_layer STREQUAL layer OR (target_layer AND target_layer IN_LIST allowed))
        continue()
      endif()
      list(FIND all_lines "${line}" index)
      math(EXPR line_number "${index} + 1")
      file(RELATIVE_PATH relative ${POLAR_SOURCE_DIR} ${file})
      string(REPLACE ";" ", " allowed_text "${allowed}")
      if(target_layer)
        set(what "layer '${target_layer}', which is not below '${layer}'")
      else()
        set(what "no layer")
      endif()
      list(APPEND violations
           "${relative}:${line_number}: includes \"${path}\" (${what}), while layer '${layer}' may include only ${allowed_text}")
    endforeach()
  endforeach()
endforeach()

list(LENGTH POLAR_LAYERS layer_count)
list(LENGTH violations violation_count)
if(violation_count GREATER 0)
  foreach(v IN LISTS violations)
    message(NOTICE "${v}")
  endforeach()
  message(FATAL_ERROR "${violation_count} include(s) cross a layer upward (layers: cmake/PolarLayers.cmake)")
endif()
message(NOTICE "layers: ${layer_count} layers, ${files_read} files, ${includes_read} quoted includes, none upward")

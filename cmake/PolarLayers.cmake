# The layers of polard (docs/architecture.md, "Layers"), lowest first. Each layer is one
# folder and one static library, polar_<layer>. A layer may use only the layers it names
# and, through them, theirs:
#  - its sources include headers of those layers (and of its own folder) only: checked by
#    the test architecture.layers (cmake/CheckLayers.cmake);
#  - its library links the libraries of earlier layers only: checked when the build is
#    configured (polar_check_layer_links), so that an upward link is a configure error.
# Included by the top-level CMakeLists.txt and, in script mode, by cmake/CheckLayers.cmake.

set(POLAR_LAYERS "")
# polar_declare_layer(NAME FOLDER [USES LAYER...] [PROTO])
# PROTO: the layer may include the generated wire schemas ("polar/v1/...").
macro(polar_declare_layer name folder)
  cmake_parse_arguments(_layer "PROTO" "" "USES" ${ARGN})
  foreach(_used IN LISTS _layer_USES)
    if(NOT _used IN_LIST POLAR_LAYERS)
      message(FATAL_ERROR "layer '${name}' uses '${_used}', which is not declared before it: "
                          "a layer may use only lower layers (cmake/PolarLayers.cmake)")
    endif()
  endforeach()
  list(APPEND POLAR_LAYERS ${name})
  set(POLAR_LAYER_FOLDER_${name} ${folder})
  set(POLAR_LAYER_USES_${name} ${_layer_USES})
  set(POLAR_LAYER_PROTO_${name} ${_layer_PROTO})
  # Everything below it, directly or through another layer.
  set(POLAR_LAYER_BELOW_${name} "")
  foreach(_used IN LISTS _layer_USES)
    list(APPEND POLAR_LAYER_BELOW_${name} ${_used} ${POLAR_LAYER_BELOW_${_used}})
    if(POLAR_LAYER_PROTO_${_used})
      set(POLAR_LAYER_PROTO_${name} TRUE)
    endif()
  endforeach()
  list(REMOVE_DUPLICATES POLAR_LAYER_BELOW_${name})
endmacro()

polar_declare_layer(core         daemon/core)
polar_declare_layer(kernels      daemon/kernels      USES core)
polar_declare_layer(demosaic     daemon/demosaic     USES kernels core PROTO)
polar_declare_layer(scene        scene               USES core)
polar_declare_layer(recording    daemon/recording    USES core)
polar_declare_layer(views        daemon/views        USES core PROTO)
polar_declare_layer(model_import daemon/model_import USES demosaic)
polar_declare_layer(config       daemon/config       USES demosaic recording)
polar_declare_layer(camera       daemon/camera       USES config)
polar_declare_layer(security     daemon/security     USES config)
polar_declare_layer(publish      daemon/publish      USES security config PROTO)
polar_declare_layer(control      daemon/control      USES publish)
polar_declare_layer(pipeline     daemon/pipeline     USES camera control recording)
polar_declare_layer(web          daemon/web          USES pipeline views)
polar_declare_layer(service      daemon/service      USES pipeline web)
polar_declare_layer(client       client              USES model_import security recording views)

# The header folders a layer's includes may name: its own and those of the layers below.
function(polar_layer_allowed_includes layer out)
  set(allowed ${layer} ${POLAR_LAYER_BELOW_${layer}})
  if(POLAR_LAYER_PROTO_${layer})
    list(APPEND allowed polar)
  endif()
  set(${out} ${allowed} PARENT_SCOPE)
endfunction()

if(CMAKE_SCRIPT_MODE_FILE)
  return()
endif()

# polar_layer_library(LAYER SOURCES file... [LIBS external-target...])
# The library polar_<LAYER> from an explicit source list, linked to the libraries of the
# layers it uses (PUBLIC) and to the external libraries it needs.
function(polar_layer_library layer)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  if(NOT layer IN_LIST POLAR_LAYERS)
    message(FATAL_ERROR "polar_layer_library: '${layer}' is not a layer of cmake/PolarLayers.cmake")
  endif()
  add_library(polar_${layer} STATIC ${ARG_SOURCES})
  polar_strict(polar_${layer})
  set(uses "")
  foreach(u IN LISTS POLAR_LAYER_USES_${layer})
    list(APPEND uses polar_${u})
  endforeach()
  target_link_libraries(polar_${layer} PUBLIC ${uses} ${ARG_LIBS})
endfunction()

# Fails the configure step if a layer's library links the library of a layer that is not
# below it (directly, or as a dependency it passes on).
function(polar_check_layer_links)
  foreach(layer IN LISTS POLAR_LAYERS)
    if(NOT TARGET polar_${layer})
      continue()
    endif()
    set(linked "")
    foreach(property LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
      get_target_property(libs polar_${layer} ${property})
      if(libs)
        list(APPEND linked ${libs})
      endif()
    endforeach()
    foreach(lib IN LISTS linked)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" lib "${lib}")
      if(lib MATCHES "^polar_(.+)$" AND CMAKE_MATCH_1 IN_LIST POLAR_LAYERS)
        set(other ${CMAKE_MATCH_1})
        if(NOT other IN_LIST POLAR_LAYER_BELOW_${layer})
          message(FATAL_ERROR "polar_${layer} links polar_${other}, which is not below it: layer "
                              "'${layer}' may use only ${POLAR_LAYER_BELOW_${layer}} (cmake/PolarLayers.cmake, "
                              "docs/architecture.md)")
        endif()
      endif()
    endforeach()
  endforeach()
endfunction()

# The "dnn" detector and retriever and the "lightglue" matcher: learned models (ONNX + sidecar
# .yaml) run through OpenCV DNN.
glvl_add_library(dnn
  SOURCES dnn.cc dnn_model.cc dnn_postprocess.cc lightglue.cc
  HEADERS dnn.h dnn_model.h dnn_postprocess.h lightglue.h
  PUBLIC_DEPS glvl_feature glvl_retrieval glvl_util opencv_core
  PRIVATE_DEPS opencv_dnn opencv_imgproc)

# The bundled models: found in the source tree from a build tree, in share/glvl/models once
# installed ($GLVL_MODEL_DIR overrides both; DnnModelDir()).
set(GLVL_DNN_INSTALL_MODEL_DIR "${CMAKE_INSTALL_FULL_DATADIR}/glvl/models")
target_compile_definitions(glvl_dnn PRIVATE
  GLVL_DNN_SOURCE_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models"
  GLVL_DNN_INSTALL_MODEL_DIR="${GLVL_DNN_INSTALL_MODEL_DIR}")
# Every model present at install time (the GLVL models appear once trained), with its card and
# licences.
install(DIRECTORY models/ DESTINATION "${CMAKE_INSTALL_DATADIR}/glvl/models"
        FILES_MATCHING PATTERN "*.onnx" PATTERN "*.yaml" PATTERN "LICENSE-*" PATTERN "*.md")

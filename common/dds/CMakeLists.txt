# common/dds: the RAII layer over Fast DDS 2.9 (the only code that includes Fast DDS headers).
neuroservo_library(dds SOURCES src/node.cpp DEPS fastrtps fastcdr Threads::Threads)
target_compile_definitions(neuroservo_dds PRIVATE
  NEUROSERVO_DEFAULT_PROFILES="${PROJECT_SOURCE_DIR}/deploy/fastdds/profiles.xml")

# The prompt reader: typed prompts -> the motions they ask for -> the default model's captions.
# Plain C++, no dependencies.
kinema_library(prompt_reader
  SOURCES prompt_tokens.cc prompt_reader.cc canonical_caption.cc)

# The prompt reader: typed prompts -> the motions they ask for -> the default model's captions.
# Plain C++, no dependencies.
kinema_library(prompt_reader
  SOURCES canonical_caption.cc motion_words.cc prompt_reader.cc prompt_tokens.cc)

// Checks a model with the installed semform: exit 0 and "valid N" when it is valid.
#include "semform/kernel/model_document.h"
#include "semform/validity/checker.h"

#include <iostream>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: consumer MODEL\n";
    return 2;
  }
  semform::validity::Checker checker;
  const semform::ModelDocument doc = semform::readModel(argv[1]);
  const semform::validity::Report r = semform::validity::checkDocument(doc, checker);
  std::cout << (r.valid() ? "valid " : "invalid ") << doc.features.size() << "\n";
  return r.valid() ? 0 : 1;
}

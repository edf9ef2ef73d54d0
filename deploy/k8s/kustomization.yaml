# kubectl apply -k deploy/k8s   (set your registry's image with `kustomize edit set image`)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - coordinator.yaml
  - worker.yaml
images:
  - name: lrod
    newTag: 0.1.0

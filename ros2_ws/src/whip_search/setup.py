from setuptools import find_packages, setup

package_name = 'whip_search'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        'Scoring and searching movements, no ROS: the in-process episode and L*, '
        'primitives, optimisers, target searches and campaigns, their logs, the pool.'
    ),
    license='Apache-2.0',
)
